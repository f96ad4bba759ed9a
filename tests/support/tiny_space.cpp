#include "tests/support/tiny_space.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/support/test_paths.h"

namespace rayfold::test {
namespace fs = std::filesystem;

std::string tiny_demo_space(const TinySpace& t) {
  const nlohmann::json space = {
      {"version", 1},
      {"scene", (source_dir() / "assets/demo/demo.glb").string()},
      {"camera", "camera"},
      {"image", {{"width", t.width}, {"height", t.height}, {"supersampling", 2}}},
      {"samples_per_pixel", 4},
      {"block", {t.block_views, t.block_lights}},
      {"dimensions",
       {{{"name", "view"}, {"kind", "camera_orbit"}, {"samples", t.views}, {"center", {0, 0.8, 0}}, {"axis", {0, 1, 0}},
         {"start_deg", -15}, {"end_deg", 15}},
        {{"name", "light"}, {"kind", "light_pendulum"}, {"samples", t.lights}, {"light", "swing"}, {"pivot", {0, 2.7, 0}},
         {"axis", {0, 0, 1}}, {"amplitude_deg", 20}}}}};
  return space.dump(2);
}

std::string compiler_stamp(const std::string& inputs) {
  std::vector<fs::path> files = {program("rayfold-compile"), source_dir() / "assets/demo/demo.glb"};
  for (const auto& entry : fs::directory_iterator(binary_dir() / "share/rayfold/shaders")) files.push_back(entry.path());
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

}  // namespace rayfold::test
