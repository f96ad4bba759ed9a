#include "tests/player/test_content.h"

#include <fstream>

#include "engine/core/file_io.h"
#include "tests/support/test_paths.h"
#include "tests/support/tiny_space.h"

namespace rayfold::test {
namespace {
namespace fs = std::filesystem;

// Blocks of 2×2 give each grid several blocks, so a path crosses block boundaries.
std::string space_text() { return tiny_demo_space({.block_views = 2, .block_lights = 2}); }

}  // namespace

TestContent test_content(std::string* error) {
  const fs::path root = binary_dir() / "test-cache";
  fs::create_directories(root);
  FileLock lock(root / "player.lock");
  const fs::path cache = root / "player";
  TestContent content{cache / "content.rfpack", cache / "space.json", cache / "work"};
  const fs::path stamp_file = cache / "stamp.txt";
  if (!(fs::exists(stamp_file) && read_text_file(stamp_file) == compiler_stamp(space_text()))) {
    fs::remove_all(cache);
    fs::create_directories(cache);
    std::ofstream(content.space) << space_text();
    const std::string command = program("rayfold-compile").string() + " all " + content.space.string() + " --work " +
                                content.work.string() + " -o " + content.pack.string() + " --ratio 48";
    std::string output;
    if (run_command(command, &output) != 0) {
      if (error) *error = command + "\n" + output;
      content.pack.clear();
    } else {
      std::ofstream(stamp_file) << compiler_stamp(space_text());
    }
  }
  return content;
}

}  // namespace rayfold::test
