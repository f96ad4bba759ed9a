// The environment-map benchmark's smoke run: rayfold-bench-envmap on a tiny space (the demo's
// vase, two views) writes a figure for every method at every kind of viewpoint, and the table.

#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/file_io.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {

TEST(EnvmapBench, TinyRunWritesItsFigures) {
  const test::ScratchDir dir;
  const std::string space =
      R"({"version": 1, "scene": ")" + (test::source_dir() / "assets/demo/demo.glb").string() + R"(",
    "camera": "camera", "image": {"width": 64, "height": 48, "supersampling": 2}, "samples_per_pixel": 4, "block": [3],
    "envmap": [{"object": "vase", "near": ["table_top", "cup"]}],
    "dimensions": [
      {"name": "view", "kind": "camera_orbit", "samples": 3, "center": [0, 0.8, 0], "axis": [0, 1, 0], "start_deg": -10, "end_deg": 10}]})";
  write_text_file_atomic(dir / "space.json", space);
  std::string output;
  const int code = test::run_command(test::program("rayfold-bench-envmap").string() +
                                         " --device cpu --validation --probe-size 16 --views 2 --space " +
                                         (dir / "space.json").string() + " --work " + (dir / "work").string() +
                                         " --out " + (dir / "out/envmap.json").string(),
                                     &output);
  ASSERT_EQ(code, 0) << output;
  const nlohmann::json report = nlohmann::json::parse(read_text_file(dir / "out/envmap.json"));
  EXPECT_EQ(report["reflector"], "vase");
  // Two test views of each kind: sampled, halfway, raised.
  ASSERT_EQ(report["views"].size(), 6u) << report.dump(1);
  for (const auto& view : report["views"]) {
    EXPECT_GE(view["pixels"].get<int>(), 4) << "pixels the vase covers wholly at 64 × 48";
    for (const char* method : {"layered", "single", "texture", "probe"}) {
      ASSERT_TRUE(view[method].is_number()) << method << " at " << view.dump();
      // Noisy at 4 samples per pixel, but a drawing of the vase, not of nothing.
      EXPECT_GT(view[method].get<double>(), 8.0) << method << " at " << view.dump();
    }
  }
  for (const char* kind : {"on", "halfway", "above"})
    EXPECT_TRUE(report["pooled_psnr_db"][kind]["layered"].is_number()) << kind;
  const std::string table = read_text_file(dir / "out/envmap.md");
  EXPECT_NE(table.find("| halfway |"), std::string::npos) << table;
}

}  // namespace
}  // namespace rayfold
