// The inference benchmark's smoke run: rayfold-bench-infer on two samples of the small demo
// space writes the JSON fields and the markdown table the benchmark page collects (speed is
// not checked; PSNR only for being a number).

#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/file_io.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {

TEST(InferBench, TinyRunWritesItsFigures) {
  const test::ScratchDir dir;
  std::string output;
  const std::string space = (test::source_dir() / "assets/demo/space-small.json").string();
  const int code =
      test::run_command(test::program("rayfold-bench-infer").string() + " --device cpu --validation --space " + space +
                            " --samples 0-1 --spp 4 --filter trilinear --baseline-spp 1 --work " +
                            (dir / "work").string() + " --out " + (dir / "out/infer.json").string(),
                        &output);
  ASSERT_EQ(code, 0) << output;
  const nlohmann::json report = nlohmann::json::parse(read_text_file(dir / "out/infer.json"));
  EXPECT_EQ(report["benchmark"], "infer");
  EXPECT_EQ(report["filter"], "trilinear");
  for (const char* stage : {"capture", "solve", "baselines", "gold_render"})
    EXPECT_GT(report["seconds_per_sample"][stage].get<double>(), 0.0) << stage;
  // Each program holds at least the Vulkan loader, lavapipe and the scene: tens of MiB, and far
  // below the machine's memory.
  for (const char* program : {"render", "infer"}) {
    EXPECT_GT(report["peak_resident_mib"][program].get<double>(), 10.0) << program;
    EXPECT_LT(report["peak_resident_mib"][program].get<double>(), 8192.0) << program;
  }
  EXPECT_GT(report["fraction_of_gold_render"].get<double>(), 0.0);
  // Trilinear capture is 54 passes per object without a repeating axis (three probes to a pass; more
  // with one), and never splits off wide footprints.
  EXPECT_GE(report["renderings_per_sample"].get<double>(), 54.0);
  EXPECT_EQ(report["wide_pixel_share"].get<double>(), 0.0);
  ASSERT_TRUE(report["objects"].contains("floor"));
  for (const char* key : {"gain_over_forward_mapping_db", "gain_over_raytraced_texture_db"})
    EXPECT_TRUE(std::isfinite(report["objects"]["floor"]["diffuse"][key].get<double>())) << key;
  const std::string table = read_text_file(dir / "out/infer.md");
  EXPECT_NE(table.find("| floor | diffuse |"), std::string::npos) << table;
}

}  // namespace
}  // namespace rayfold
