// rayfold-play's window front end as a user runs it, on a virtual X server (Xvfb) with lavapipe
// presenting and the validation layer on: the frame it presents at --start is the headless
// player's frame of that point, read back from the swapchain image (--capture); a damaged pack is
// refused with one line naming it before any window opens; no display gives one line too.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "engine/image/png.h"
#include "tests/support/test_content.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {
namespace fs = std::filesystem;

std::string play() { return test::program("rayfold-play").string(); }

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

bool have_xvfb() { return test::run_command("command -v xvfb-run >/dev/null 2>&1") == 0; }

// Runs rayfold-play in a window on a fresh virtual screen (-a picks a free display number).
int play_in_xvfb(const std::string& args, std::string* output) {
  return test::run_command("xvfb-run -a -s '-screen 0 640x480x24' " + play() + " " + args, output);
}

// The largest difference of any colour channel, in 8-bit steps; alpha is left out (the window
// is opaque, headless frames have none).
int max_channel_difference(const Image& a, const Image& b) {
  float worst = 0;
  for (size_t i = 0; i < a.pixel_count(); ++i)
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(a.pixels()[i][c] - b.pixels()[i][c]));
  return static_cast<int>(std::lround(worst * 255.0f));
}

// Largest minus smallest 8-bit value of the green channel: a blank frame has 0.
int green_range(const Image& image) {
  float lo = 1, hi = 0;
  for (const auto& p : image.pixels()) lo = std::min(lo, p.g), hi = std::max(hi, p.g);
  return static_cast<int>(std::lround((hi - lo) * 255.0f));
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  size_t start = 0;
  while (start < text.size()) {
    const size_t end = text.find('\n', start);
    lines.push_back(text.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return lines;
}

class PlayerWindowTest : public testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    content_ = test::test_content(&error);
    ASSERT_FALSE(content_.pack.empty()) << error;
  }
  test::TestContent content_;
  test::ScratchDir scratch_;
};

TEST_F(PlayerWindowTest, PresentedFrameMatchesHeadlessFrame) {
  if (!have_xvfb()) GTEST_SKIP() << "xvfb-run is not installed (scripts/setup.sh installs it)";

  // Headless: the point the window starts at, then another one to show --start decides the frame.
  const fs::path trajectory = scratch_ / "points.txt";
  std::ofstream(trajectory) << "2 1\n0 0\n";
  std::string output;
  ASSERT_EQ(test::run_command(play() + " " + quoted(content_.pack) + " --headless --validation --trajectory " +
                                  quoted(trajectory) + " --frames 0 --out " + quoted(scratch_ / "headless"),
                              &output),
            0)
      << output;

  // The window: two presented frames at (2, 1), the last one read back from the swapchain.
  const fs::path capture = scratch_ / "window.png";
  ASSERT_EQ(play_in_xvfb(quoted(content_.pack) + " --validation --start 2,1 --frames 2 --capture " + quoted(capture),
                         &output),
            0)
      << output;
  EXPECT_NE(output.find("Space auto-plays"), std::string::npos) << "the controls are printed at start\n" << output;

  const Image window = read_png(capture, false);
  const Image same = read_png(scratch_ / "headless/frame-0000.png", false);
  const Image other = read_png(scratch_ / "headless/frame-0001.png", false);
  ASSERT_EQ(window.width(), same.width());
  ASSERT_EQ(window.height(), same.height());
  EXPECT_EQ(window.width(), 64);  // the content's frame size, the window's default
  EXPECT_GT(green_range(window), 16) << "the presented frame is blank";
  // Both are the same display image, once blitted to the swapchain and once read back directly,
  // so they should agree exactly; one 8-bit step is allowed for a swapchain that rounds.
  EXPECT_LE(max_channel_difference(window, same), 1);
  EXPECT_GT(max_channel_difference(window, other), 8) << "the frame does not depend on --start";
}

TEST_F(PlayerWindowTest, CorruptPackIsRefusedBeforeAnyWindowOpens) {
  const fs::path pack = scratch_ / "corrupt.rfpack";
  fs::copy_file(content_.pack, pack);
  {
    // Flip one byte in the middle: inside the coded streams, which the pack's checksums cover.
    std::fstream file(pack, std::ios::in | std::ios::out | std::ios::binary);
    const auto middle = static_cast<std::streamoff>(fs::file_size(pack) / 2);
    file.seekg(middle);
    const char byte = static_cast<char>(file.get() ^ 0x5a);
    file.seekp(middle);
    file.put(byte);
  }
  // Without a display, opening a window would fail with a different message.
  std::string output;
  const int code =
      test::run_command("env -u DISPLAY -u WAYLAND_DISPLAY " + play() + " " + quoted(pack) + " --frames 1", &output);
  EXPECT_EQ(code, 65) << output;  // bad input (EX_DATAERR)
  const std::vector<std::string> lines = lines_of(output);
  ASSERT_EQ(lines.size(), 1u) << output;
  EXPECT_NE(lines[0].find(pack.string()), std::string::npos) << output;
  EXPECT_EQ(lines[0].find("window"), std::string::npos) << output;
}

TEST_F(PlayerWindowTest, NoDisplayIsOneLine) {
  std::string output;
  const int code =
      test::run_command("env -u DISPLAY -u WAYLAND_DISPLAY " + play() + " " + quoted(content_.pack) + " --frames 1",
                        &output);
  EXPECT_EQ(code, 69) << output;  // the device (here the display) is unavailable (EX_UNAVAILABLE)
  const std::vector<std::string> lines = lines_of(output);
  ASSERT_EQ(lines.size(), 1u) << output;
  EXPECT_NE(lines[0].find("cannot open a window: "), std::string::npos) << output;
}

}  // namespace
}  // namespace rayfold
