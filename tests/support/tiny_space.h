#pragma once
// What the end-to-end tests that compile the demo scene share: a tiny space of it (views ×
// light positions at a small frame size), a stamp that changes whenever the compiler, its shaders
// or the space do (so a cached work directory is rebuilt exactly when it must), and a file lock
// that serializes the test processes ctest runs in parallel on one cache.

#include <filesystem>
#include <string>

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
