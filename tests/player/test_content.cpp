#include "tests/player/test_content.h"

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
namespace {
namespace fs = std::filesystem;

std::string space_text() {
  const nlohmann::json space = {
      {"version", 1},
      {"scene", (source_dir() / "assets/demo/demo.glb").string()},
      {"camera", "camera"},
      {"image", {{"width", 64}, {"height", 48}, {"supersampling", 2}}},
      {"samples_per_pixel", 4},
      {"block", {2, 2}},
      {"dimensions",
       {{{"name", "view"}, {"kind", "camera_orbit"}, {"samples", 4}, {"center", {0, 0.8, 0}}, {"axis", {0, 1, 0}},
         {"start_deg", -15}, {"end_deg", 15}},
        {{"name", "light"}, {"kind", "light_pendulum"}, {"samples", 2}, {"light", "swing"}, {"pivot", {0, 2.7, 0}},
         {"axis", {0, 0, 1}}, {"amplitude_deg", 20}}}}};
  return space.dump(2);
}

std::string stamp() {
  std::vector<fs::path> files = {program("rayfold-compile"), source_dir() / "assets/demo/demo.glb"};
  for (const auto& entry : fs::directory_iterator(binary_dir() / "share/rayfold/shaders")) files.push_back(entry.path());
  std::sort(files.begin() + 2, files.end());
  std::ostringstream s;
  for (const fs::path& p : files)
    s << p.string() << ' ' << fs::file_size(p) << ' ' << fs::last_write_time(p).time_since_epoch().count() << '\n';
  s << space_text();
  return s.str();
}

}  // namespace

TestContent test_content(std::string* error) {
  const fs::path root = binary_dir() / "test-cache";
  fs::create_directories(root);
  const int lock = ::open((root / "player.lock").c_str(), O_CREAT | O_RDWR, 0644);
  if (lock >= 0) ::flock(lock, LOCK_EX);
  const fs::path cache = root / "player";
  TestContent content{cache / "content.rfpack", cache / "space.json", cache / "work"};
  const fs::path stamp_file = cache / "stamp.txt";
  if (!(fs::exists(stamp_file) && read_text_file(stamp_file) == stamp())) {
    fs::remove_all(cache);
    fs::create_directories(cache);
    std::ofstream(content.space) << space_text();
    // Blocks of 2×2 give each grid several blocks, so a path crosses block boundaries.
    const std::string command = program("rayfold-compile").string() + " all " + content.space.string() + " --work " +
                                content.work.string() + " -o " + content.pack.string() + " --ratio 48";
    std::string output;
    if (run_command(command, &output) != 0) {
      if (error) *error = command + "\n" + output;
      content.pack.clear();
    } else {
      std::ofstream(stamp_file) << stamp();
    }
  }
  if (lock >= 0) ::close(lock);
  return content;
}

}  // namespace rayfold::test
