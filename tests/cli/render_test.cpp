// `rayfold-compile render` as a user runs it: resumable after a kill, deterministic files,
// nothing written for a bad sample list, the report's render section.

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/file_io.h"
#include "tests/support/test_paths.h"

extern char** environ;

namespace rayfold {
namespace {
namespace fs = std::filesystem;

std::string compile() { return test::program("rayfold-compile").string(); }
std::string small_space() { return (test::source_dir() / "assets/demo/space-small.json").string(); }

int count_finished(const fs::path& work) {
  int n = 0;
  if (!fs::exists(work / "samples")) return 0;
  for (const auto& entry : fs::directory_iterator(work / "samples")) n += fs::exists(entry.path() / "gold.key");
  return n;
}

TEST(Render, ResumesAfterAKillWithoutRedoingFinishedSamples) {
  test::ScratchDir dir;
  const fs::path work = dir / "work";
  const std::string work_arg = work.string(), space = small_space();
  const char* argv[] = {"rayfold-compile", "render", space.c_str(), "--work", work_arg.c_str(), "--samples", "0-7",
                        "--spp",           "4",      "--threads",   "1",      nullptr};
  // The render stops itself once two samples are complete (compiler/render_stage.cpp's test
  // knob), and is killed there: a deterministic point, whatever the machine's speed.
  std::vector<std::string> env_strings = {"RAYFOLD_TEST_STOP_AFTER_SAMPLES=2"};
  for (char** e = environ; *e; ++e)
    if (std::string(*e).rfind("RAYFOLD_TEST_STOP_AFTER_SAMPLES=", 0) != 0) env_strings.emplace_back(*e);
  std::vector<char*> env;
  for (std::string& e : env_strings) env.push_back(e.data());
  env.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, compile().c_str(), nullptr, nullptr, const_cast<char**>(argv), env.data()), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, WUNTRACED), pid);
  ASSERT_TRUE(WIFSTOPPED(status)) << "the render ended (status " << status << ") instead of stopping after two samples";
  kill(pid, SIGKILL);
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  const int finished = count_finished(work);
  ASSERT_EQ(finished, 2);

  std::map<std::string, fs::file_time_type> before;
  for (const auto& entry : fs::directory_iterator(work / "samples"))
    if (fs::exists(entry.path() / "gold.key"))
      before[entry.path().filename()] = fs::last_write_time(entry.path() / "gold.exr");
  // No temporary of the killed write is mistaken for a product: only complete samples have keys.

  std::string output;
  ASSERT_EQ(test::run_command(compile() + " render " + space + " --work " + work_arg + " --samples 0-7 --spp 4",
                              &output),
            0)
      << output;
  EXPECT_EQ(count_finished(work), 8);
  for (const auto& [name, time] : before)
    EXPECT_EQ(fs::last_write_time(work / "samples" / name / "gold.exr"), time)
        << "sample " << name << " was re-rendered";
  const auto report = nlohmann::json::parse(read_text_file(work / "report.json"));
  EXPECT_EQ(report["render"]["skipped"].get<int>(), finished);
  EXPECT_EQ(report["render"]["rendered"].get<int>(), 8 - finished);
  EXPECT_GT(report["render"]["rays_per_second_per_core"].get<double>(), 0.0);
  EXPECT_GT(report["render"]["seconds_per_sample"].get<double>(), 0.0);
}

TEST(Render, SameBitsWithAnyThreadCount) {
  test::ScratchDir dir;
  for (const char* threads : {"1", "2"}) {
    std::string output;
    ASSERT_EQ(test::run_command(compile() + " render " + small_space() + " --work " + (dir / threads).string() +
                                    " --samples 5 --spp 4 --threads " + threads,
                                &output),
              0)
        << output;
  }
  EXPECT_EQ(read_file(dir / "1/samples/5/gold.exr"), read_file(dir / "2/samples/5/gold.exr"));
}

TEST(Render, OutOfRangeSampleListWritesNothing) {
  test::ScratchDir dir;
  std::string output;
  EXPECT_EQ(test::run_command(compile() + " render " + small_space() + " --work " + (dir / "work").string() +
                                  " --samples 30-40",
                              &output),
            64)
      << output;
  EXPECT_NE(output.find("out of range"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(dir / "work"));
}

// A negative clamp or threshold, or min_samples above the samples per pixel: one bad-input line
// naming the field, exit 65, and no work directory.
TEST(Render, BadSamplingSettingsAreOneLineAndWriteNothing) {
  test::ScratchDir dir;
  const std::vector<std::byte> text = read_file(small_space());
  nlohmann::json base = nlohmann::json::parse(reinterpret_cast<const char*>(text.data()),
                                              reinterpret_cast<const char*>(text.data()) + text.size());
  base["scene"] = (test::source_dir() / "assets/demo/demo.glb").string();
  base["samples_per_pixel"] = 16;
  const std::pair<const char*, nlohmann::json> cases[] = {
      {"clamp_indirect", -1.0}, {"clamp_direct", -0.5}, {"noise_threshold", -0.01}};
  int k = 0;
  auto expect_refused = [&](const nlohmann::json& doc, const std::string& needle) {
    const fs::path space = dir / fmt::format("bad-sampling-{}.json", k++);
    write_text_file_atomic(space, doc.dump());
    std::string output;
    const int code = test::run_command(compile() + " render " + space.string() + " --work " + (dir / "work").string(),
                                       &output);
    EXPECT_EQ(code, 65) << output;
    EXPECT_NE(output.find(needle), std::string::npos) << output;
    EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << output;
    EXPECT_FALSE(fs::exists(dir / "work"));
  };
  for (const auto& [field, value] : cases) {
    nlohmann::json doc = base;
    doc[field] = value;
    expect_refused(doc, fmt::format("field '{}' must not be negative", field));
  }
  nlohmann::json doc = base;
  doc["noise_threshold"] = 0.01;
  doc["min_samples"] = 17;  // above the 16 samples per pixel set above
  expect_refused(doc, "field 'min_samples' must be an integer from 1 to 16, not 17");
}

}  // namespace
}  // namespace rayfold
