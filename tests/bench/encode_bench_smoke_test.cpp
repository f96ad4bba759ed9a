// The compression benchmark's smoke run: rayfold-bench-encode on a tiny space writes the JSON
// fields and the markdown table the benchmark page collects. The video baselines need ffmpeg,
// which the test set-up does not install, so they are skipped here.

#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/file_io.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {

TEST(EncodeBench, TinyRunWritesItsFigures) {
  const test::ScratchDir dir;
  const std::string space =
      R"({"version": 1, "scene": ")" + (test::source_dir() / "assets/demo/demo.glb").string() + R"(",
    "camera": "camera", "image": {"width": 48, "height": 36, "supersampling": 2}, "samples_per_pixel": 4, "block": [2, 2],
    "dimensions": [
      {"name": "view", "kind": "camera_orbit", "samples": 3, "center": [0, 0.8, 0], "axis": [0, 1, 0], "start_deg": -10, "end_deg": 10},
      {"name": "light", "kind": "light_pendulum", "samples": 2, "light": "swing", "pivot": [0, 2.7, 0], "axis": [0, 0, 1], "amplitude_deg": 35}]})";
  write_text_file_atomic(dir / "space.json", space);
  std::string output;
  const int code =
      test::run_command(test::program("rayfold-bench-encode").string() + " --device cpu --validation --space " +
                            (dir / "space.json").string() + " --ratios 4,8 --no-video --work " +
                            (dir / "work").string() + " --out " + (dir / "out/encode.json").string(),
                        &output);
  ASSERT_EQ(code, 0) << output;
  const nlohmann::json report = nlohmann::json::parse(read_text_file(dir / "out/encode.json"));
  EXPECT_EQ(report["benchmark"], "encode");
  ASSERT_EQ(report["ratios"].size(), 2u);
  for (const auto& entry : report["ratios"]) {
    for (const char* variant : {"dct", "wavelet", "dct_uniform", "dct_combined_layers"}) {
      ASSERT_TRUE(entry.contains(variant)) << variant;
      EXPECT_TRUE(std::isfinite(entry[variant]["psnr_db"].get<double>())) << variant;
      // Never above the target; within 3% of it for the DCT codec. The wavelet codec's smallest
      // streams (~200 bytes of J2K headers) are coarse steps for content this small: 6%.
      const double ratio = entry[variant]["achieved_ratio"].get<double>() / entry["ratio"].get<double>();
      EXPECT_GE(ratio, 1.0 - 1e-9) << variant;
      EXPECT_LE(ratio, std::string(variant) == "wavelet" ? 1.06 : 1.03) << variant;
    }
    EXPECT_TRUE(std::isfinite(entry["adaptive_mse_change"].get<double>()));
    EXPECT_TRUE(std::isfinite(entry["separate_layers_mse_change"].get<double>()));
  }
  const std::string table = read_text_file(dir / "out/encode.md");
  EXPECT_NE(table.find("| 4:1 |"), std::string::npos) << table;
}

}  // namespace
}  // namespace rayfold
