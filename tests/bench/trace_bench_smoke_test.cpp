// The trace benchmark's smoke run: tiny size, one sample per pixel; the JSON has its fields.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/file_io.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {

TEST(TraceBench, SmokeRunWritesTheResults) {
  test::ScratchDir dir;
  const auto out = dir / "trace.json";
  const std::string command = test::program("rayfold-bench-trace").string() +
                              " --width 32 --height 24 --spp 1 --sample 0 --threads 2 --space " +
                              (test::source_dir() / "assets/demo/space-small.json").string() + " --out " + out.string();
  std::string output;
  ASSERT_EQ(test::run_command(command, &output), 0) << output;
  EXPECT_NE(output.find("ratio"), std::string::npos) << "prints its table: " << output;

  const nlohmann::json j = nlohmann::json::parse(read_text_file(out));
  EXPECT_EQ(j.at("benchmark"), "trace");
  EXPECT_EQ(j.at("width"), 32);
  EXPECT_EQ(j.at("height"), 24);
  EXPECT_EQ(j.at("samples_per_pixel"), 1);
  EXPECT_EQ(j.at("renderer").at("rays").at("primary"), 32 * 24);
  EXPECT_GT(j.at("renderer").at("rays_per_second_per_core").get<double>(), 0.0);
  EXPECT_EQ(j.at("bare_primary").at("rays"), 32 * 24);
  EXPECT_GT(j.at("bare_primary").at("rays_per_second_per_core").get<double>(), 0.0);
  EXPECT_GT(j.at("ratio").get<double>(), 0.0);
  EXPECT_GT(j.at("ratio_cpu_time").get<double>(), 0.0);
  EXPECT_GT(j.at("renderer").at("rays_per_cpu_second").get<double>(), 0.0);
  EXPECT_GT(j.at("seconds_per_sample").get<double>(), 0.0);
  EXPECT_GE(j.at("noise").at("pixel_rms_standard_error").get<double>(), 0.0);
  EXPECT_GE(j.at("noise").at("mean_pixel_standard_error").get<double>(), 0.0);
  EXPECT_TRUE(j.at("noise").contains("method"));
}

}  // namespace
}  // namespace rayfold
