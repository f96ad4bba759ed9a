#include "engine/core/progress.h"

#include <gtest/gtest.h>

#include "engine/core/log.h"

namespace rayfold {

// Under ctest stderr is not a terminal, so the bar prints plain lines: one per decile.
TEST(ProgressBar, PlainLinesAtEveryTenPercentWhenNotATerminal) {
  const log::Level saved = log::level();
  log::set_level(log::Level::Info);
  testing::internal::CaptureStderr();
  {
    ProgressBar bar("render", 100, "samples");
    for (int i = 0; i < 100; ++i) bar.advance();
    bar.set_detail("3.0 Mrays/s");
  }
  const std::string out = testing::internal::GetCapturedStderr();
  log::set_level(saved);
  int lines = 0;
  for (char c : out) lines += c == '\n';
  EXPECT_EQ(lines, 11) << out;  // 0%, 10%, ..., 100%
  EXPECT_NE(out.find("render: 100/100 samples (100%"), std::string::npos) << out;
  EXPECT_EQ(out.find('\r'), std::string::npos) << "no carriage returns in logs";
}

}  // namespace rayfold
