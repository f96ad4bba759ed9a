#include "tests/support/tiny_space.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/core/file_io.h"

#include "tests/support/test_paths.h"

namespace rayfold::test {
namespace fs = std::filesystem;

std::string tiny_demo_space(const TinySpace& t) {
  const nlohmann::json space = {{"version", 1},
                                {"scene", (source_dir() / "assets/demo/demo.glb").string()},
                                {"camera", "camera"},
                                {"image", {{"width", t.width}, {"height", t.height}, {"supersampling", 2}}},
                                {"samples_per_pixel", 4},
                                {"block", {t.block_views, t.block_lights}},
                                {"dimensions",
                                 {{{"name", "view"},
                                   {"kind", "camera_orbit"},
                                   {"samples", t.views},
                                   {"center", {0, 0.8, 0}},
                                   {"axis", {0, 1, 0}},
                                   {"start_deg", -15},
                                   {"end_deg", 15}},
                                  {{"name", "light"},
                                   {"kind", "light_pendulum"},
                                   {"samples", t.lights},
                                   {"light", "swing"},
                                   {"pivot", {0, 2.7, 0}},
                                   {"axis", {0, 0, 1}},
                                   {"amplitude_deg", 20}}}}};
  return space.dump(2);
}

std::string compiler_stamp(const std::string& inputs) {
  std::vector<fs::path> files = {program("rayfold-compile"), source_dir() / "assets/demo/demo.glb"};
  for (const auto& entry : fs::directory_iterator(binary_dir() / "share/rayfold/shaders"))
    files.push_back(entry.path());
  std::sort(files.begin() + 2, files.end());
  std::ostringstream s;
  for (const fs::path& p : files)
    s << p.string() << ' ' << fs::file_size(p) << ' ' << fs::last_write_time(p).time_since_epoch().count() << '\n';
  s << inputs;
  return s.str();
}

FileLock::FileLock(const fs::path& path) : fd_(::open(path.c_str(), O_CREAT | O_RDWR, 0644)) {
  if (fd_ >= 0) ::flock(fd_, LOCK_EX);
}

FileLock::~FileLock() {
  if (fd_ >= 0) ::close(fd_);
}

CachedWork cached_work(const std::string& name, const std::string& space_text, const std::vector<std::string>& stages) {
  const fs::path root = binary_dir() / "test-cache";
  fs::create_directories(root);
  FileLock lock(root / (name + ".lock"));
  CachedWork cached{root / name, root / name / "space.json", root / name / "work", false, {}};
  const fs::path stamp_file = cached.dir / "stamp.txt";
  const std::string stamp = compiler_stamp(space_text + "\n" + [&] {
    std::string all;
    for (const std::string& s : stages) all += s + "\n";
    return all;
  }());
  if (fs::exists(stamp_file) && read_text_file(stamp_file) == stamp) {
    cached.ready = true;
    return cached;
  }
  fs::remove_all(cached.dir);
  fs::create_directories(cached.dir);
  std::ofstream(cached.space) << space_text;
  for (std::string args : stages) {
    for (const auto& [key, value] : {std::pair<std::string, std::string>{"{space}", cached.space.string()},
                                     {"{work}", cached.work.string()},
                                     {"{dir}", cached.dir.string()}})
      for (size_t at; (at = args.find(key)) != std::string::npos;) args.replace(at, key.size(), value);
    const std::string command = program("rayfold-compile").string() + " " + args;
    if (run_command(command, &cached.output) != 0) {
      cached.output = command + "\n" + cached.output;
      return cached;
    }
  }
  std::ofstream(stamp_file) << stamp;
  cached.ready = true;
  return cached;
}

}  // namespace rayfold::test
