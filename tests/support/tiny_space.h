#pragma once
// What the end-to-end tests that compile the demo scene share: a tiny space of it (views ×
// light positions at a small frame size), a stamp that changes whenever the compiler, its shaders
// or the space do (so a cached work directory is rebuilt exactly when it must), and a file lock
// that serializes the test processes ctest runs in parallel on one cache.

#include <filesystem>
#include <string>
#include <vector>

namespace rayfold::test {

struct TinySpace {
  int width = 64, height = 48;
  int views = 4, lights = 2;
  int block_views = 4, block_lights = 2;
};

// space.json text of the demo scene (absolute scene path): a ±15° orbit and a ±20° pendulum.
std::string tiny_demo_space(const TinySpace& space);

// rayfold-compile, the demo scene and every shader (path, size, time), then `inputs`.
std::string compiler_stamp(const std::string& inputs);

// A work directory built once and shared: build-tree test-cache/<name>/ holding space.json (the
// given text) and work/, made by running `rayfold-compile ARGS` for each entry of `stages`
// (in which "{space}", "{work}" and "{dir}" stand for those paths) unless the stamp left by the
// last successful build is current. Under a lock, so parallel test processes build it once.
struct CachedWork {
  std::filesystem::path dir, space, work;
  bool ready = false;
  std::string output;  // the compiler's output when a stage failed
};
CachedWork cached_work(const std::string& name, const std::string& space_text, const std::vector<std::string>& stages);

class FileLock {
 public:
  explicit FileLock(const std::filesystem::path& path);
  ~FileLock();
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_;
};

}  // namespace rayfold::test
