// `rayfold-play --headless` as a user runs it: frames and timing.json on the tiny test pack,
// and the one-line errors for damaged packs and bad arguments, which come before any output
// (or window) exists.

#include <gtest/gtest.h>

#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "engine/core/file_io.h"
#include "engine/image/png.h"
#include "player/trajectory.h"
#include "tests/support/test_content.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

class PlayCli : public testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    content_ = test::test_content(&error);
    ASSERT_FALSE(content_.pack.empty()) << "building the test content failed:\n" << error;
  }
  static std::string play() { return test::program("rayfold-play").string() + " --validation"; }
  test::TestContent content_;
};

// The program's output lines.
std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) lines.push_back(line);
  return lines;
}

TEST_F(PlayCli, HeadlessWritesFramesAndTiming) {
  test::ScratchDir dir;
  std::string output;
  ASSERT_EQ(test::run_command(play() + " " + content_.pack.string() + " --headless --exr --out " +
                                  (dir / "out").string(),
                              &output),
            0)
      << output;
  const json timing = json::parse(read_text_file(dir / "out/timing.json"));
  // The diagonal visits each sample of the longest dimension (4 views).
  ASSERT_EQ(timing.at("frames").get<size_t>(), 4u);
  ASSERT_EQ(timing.at("per_frame").size(), 4u);
  double sum = 0, worst = 0;
  const std::vector<uint32_t> samples = {4, 2};
  const auto diagonal = player::diagonal_trajectory(samples, 4);
  for (size_t i = 0; i < 4; ++i) {
    const json& f = timing["per_frame"][i];
    sum += f.at("ms").get<double>();
    worst = std::max(worst, f.at("ms").get<double>());
    const auto n = player::nearest_sample(diagonal[i], samples);
    EXPECT_EQ(f.at("sample").get<size_t>(), n[0] + 4 * n[1]) << "frame " << i;
    const Image frame = read_png(dir / fmt::format("out/frame-{:04}.png", i), false);
    EXPECT_EQ(frame.width(), 64);
    EXPECT_EQ(frame.height(), 48);
    EXPECT_TRUE(fs::exists(dir / fmt::format("out/frame-{:04}.exr", i)));
  }
  EXPECT_NEAR(timing.at("avg_ms").get<double>(), sum / 4, 1e-9);
  EXPECT_DOUBLE_EQ(timing.at("worst_ms").get<double>(), worst);
  EXPECT_LE(timing.at("median_ms").get<double>(), worst);
  for (const char* stage : {"entropy_decode_ms", "gpu_decode_ms", "additions_ms", "draw_ms"})
    EXPECT_GE(timing.at("stages").at(stage).get<double>(), 0.0) << stage;
  EXPECT_GT(timing.at("stages").at("draw_ms").get<double>(), 0.0);
  EXPECT_GT(timing.at("cache").at("decodes").get<size_t>(), 0u);
}

TEST_F(PlayCli, ATrajectoryFileAndASizeAreHonoured) {
  test::ScratchDir dir;
  std::ofstream(dir / "path.txt") << "3 1\n0 0\n";
  std::string output;
  ASSERT_EQ(test::run_command(play() + " " + content_.pack.string() + " --headless --size 80x60 --trajectory " +
                                  (dir / "path.txt").string() + " --out " + (dir / "out").string(),
                              &output),
            0)
      << output;
  const json timing = json::parse(read_text_file(dir / "out/timing.json"));
  ASSERT_EQ(timing.at("frames").get<size_t>(), 2u);
  EXPECT_EQ(timing["per_frame"][0].at("sample").get<size_t>(), 7u);
  EXPECT_EQ(read_png(dir / "out/frame-0001.png", false).width(), 80);
}

TEST_F(PlayCli, DamagedPacksFailWithOneLineBeforeAnyOutput) {
  test::ScratchDir dir;
  const std::vector<std::byte> bytes = read_file(content_.pack);
  auto write = [&](const std::string& name, std::vector<std::byte> b) {
    std::ofstream(dir / name, std::ios::binary)
        .write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
    return (dir / name).string();
  };
  std::vector<std::byte> corrupt = bytes;
  corrupt[corrupt.size() / 2] ^= std::byte{0x5a};
  const std::vector<std::byte> truncated(bytes.begin(), bytes.begin() + std::ptrdiff_t(bytes.size() * 2 / 3));
  for (const std::string& pack :
       {write("corrupt.rfpack", corrupt), write("truncated.rfpack", truncated), (dir / "none.rfpack").string()}) {
    for (const std::string& mode :
         {std::string(" --headless --out ") + (dir / "out").string(), std::string(" --frames 1")}) {
      std::string output;
      // No display: had the window path started, it would fail differently.
      const int code = test::run_command("env -u DISPLAY -u WAYLAND_DISPLAY " + play() + " " + pack + mode, &output);
      EXPECT_NE(code, 0) << pack << mode;
      const auto lines = lines_of(output);
      ASSERT_EQ(lines.size(), 1u) << output;
      EXPECT_EQ(lines[0].rfind("rayfold-play: error: ", 0), 0u) << lines[0];
      EXPECT_NE(lines[0].find(fs::path(pack).filename().string()), std::string::npos) << lines[0];
      EXPECT_EQ(lines[0].find("window"), std::string::npos) << lines[0];
      EXPECT_FALSE(fs::exists(dir / "out")) << "output written for " << pack;
    }
  }
}

TEST_F(PlayCli, BadArgumentsAreUsageErrors) {
  test::ScratchDir dir;
  std::ofstream(dir / "path.txt") << "9 0\n";
  const std::string pack = content_.pack.string(), out = " --out " + (dir / "out").string();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {" --headless --size 0x10" + out, "--size"},
      {" --headless", "--out"},
      {" --headless --size 12000x9000" + out, "allows"},
      {" --headless --trajectory " + (dir / "path.txt").string() + out, "path.txt"},
  };
  for (const auto& [args, mention] : cases) {
    std::string output;
    EXPECT_NE(test::run_command(play() + " " + pack + args, &output), 0) << args;
    const auto lines = lines_of(output);
    ASSERT_EQ(lines.size(), 1u) << output;
    EXPECT_NE(lines[0].find(mention), std::string::npos) << lines[0];
    EXPECT_FALSE(fs::exists(dir / "out")) << args;
  }
}

}  // namespace
}  // namespace rayfold
