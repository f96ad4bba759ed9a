#include "tests/support/test_paths.h"

#include "tests/support/shared_sample.h"

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

namespace rayfold::test {
namespace fs = std::filesystem;

fs::path source_dir() { return RAYFOLD_SOURCE_DIR; }
fs::path binary_dir() { return RAYFOLD_BINARY_DIR; }

fs::path shared_dir() {
  if (const char* env = std::getenv("RAYFOLD_SHARED_DIR"); env && *env) return env;
  return source_dir().parent_path() / "shared";
}

fs::path program(const std::string& name) { return binary_dir() / "bin" / name; }

bool samples_required() {
  auto is = [](const char* name, std::initializer_list<const char*> values) {
    const char* v = std::getenv(name);
    if (!v) return false;
    for (const char* value : values)
      if (std::string(v) == value) return true;
    return false;
  };
  return is("CI", {"true", "1"}) || is("RAYFOLD_REQUIRE_SAMPLES", {"1"});
}

fs::path cornell_dir() { return shared_dir() / "samples/cycles-cornell"; }

fs::path write_cornell_space(const fs::path& dir) {
  const nlohmann::json space = {{"version", 1},
                                {"scene", (cornell_dir() / "cornell.gltf").string()},
                                {"camera", "camera"},
                                {"image", {{"width", 160}, {"height", 120}}},
                                {"samples_per_pixel", 64},
                                {"dimensions",
                                 {{{"name", "orbit"}, {"kind", "animation"}, {"samples", 4}, {"animation", "orbit"}},
                                  {{"name", "lift"}, {"kind", "animation"}, {"samples", 2}, {"animation", "lift"}}}}};
  std::ofstream(dir / "space.json") << space.dump(2);
  return dir / "space.json";
}

std::string missing_sample_message(const fs::path& path) {
  return "missing shared sample " + path.string() +
         (samples_required() ? " (required under CI=true or RAYFOLD_REQUIRE_SAMPLES=1)"
                             : ": skipped (CI=true or RAYFOLD_REQUIRE_SAMPLES=1 makes this a failure)");
}

ScratchDir::ScratchDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "scratch";
  for (char& c : name)
    if (c == '/') c = '_';
  path_ = fs::temp_directory_path() / ("rayfold-test-" + std::to_string(::getpid())) / name;
  fs::remove_all(path_);
  fs::create_directories(path_);
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
  fs::remove(path_.parent_path(), ec);  // only succeeds once empty
}

int run_command(const std::string& command, std::string* output) {
  const std::string full = command + " 2>&1";
  FILE* pipe = ::popen(full.c_str(), "r");
  if (!pipe) return -1;
  std::array<char, 4096> buffer{};
  std::string text;
  while (size_t n = std::fread(buffer.data(), 1, buffer.size(), pipe)) text.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  if (output) *output = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace rayfold::test
