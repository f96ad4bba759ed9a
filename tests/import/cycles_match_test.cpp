// Our renderer against Blender's on the same glTF: `rayfold-compile render` of
// shared/samples/cycles-cornell/cornell.gltf must agree with the Cycles renders beside it (Blender
// 3.4.1's glTF importer, 64 spp) in each frame's per-channel mean radiance and in PSNR, which
// checks the light-unit convention of docs/layers.md ("Units"): KHR_lights_punctual candela and
// lux divided by 683 lm/W, emissive factor × emissiveStrength taken as radiance, as Blender's
// importer and Cycles do.
//
// Both sides are Monte Carlo renders at 64 spp of a dim room, so the PSNR is bounded by the noise
// of both; it is measured on the 8-bit sRGB display values (linear radiance clamped to [0, 1],
// the sRGB curve, rounded; Blender's Standard view transform, as the sample's PNG previews),
// peak 255, over R, G and B.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/image/color.h"
#include "engine/image/exr.h"
#include "engine/image/metrics.h"
#include "engine/trace/gold_layers.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {
namespace fs = std::filesystem;

constexpr int kWidth = 160, kHeight = 120;
constexpr int kSpp = 64;  // the Cycles renders' own sample count

fs::path cornell_dir() { return test::shared_dir() / "samples/cycles-cornell"; }

// The sample's space (docs/layers.md, the import example), the glTF by absolute path.
fs::path write_cornell_space(const fs::path& dir) {
  const nlohmann::json space = {
      {"version", 1},
      {"scene", (cornell_dir() / "cornell.gltf").string()},
      {"camera", "camera"},
      {"image", {{"width", kWidth}, {"height", kHeight}}},
      {"samples_per_pixel", kSpp},
      {"dimensions",
       {{{"name", "orbit"}, {"kind", "animation"}, {"samples", 4}, {"animation", "orbit"}},
        {{"name", "lift"}, {"kind", "animation"}, {"samples", 2}, {"animation", "lift"}}}}};
  std::ofstream(dir / "space.json") << space.dump(2);
  return dir / "space.json";
}

// Blender's Standard view transform on 8 bits: clamp, sRGB, round.
Image display_8bit(const Image& linear) {
  Image out(linear.width(), linear.height());
  for (size_t p = 0; p < linear.pixel_count(); ++p)
    for (int c = 0; c < 3; ++c)
      out.pixels()[p][c] = std::round(linear_to_srgb(std::clamp(linear.pixels()[p][c], 0.0f, 1.0f)) * 255.0f) / 255.0f;
  return out;
}

glm::dvec3 frame_mean(const Image& image) {
  glm::dvec3 sum(0.0);
  for (const glm::vec4& p : image.pixels()) sum += glm::dvec3(p);
  return sum / static_cast<double>(image.pixel_count());
}

}  // namespace

// Measured (RelWithDebInfo, 64 spp, seed default), ours/Cycles per-channel frame mean and 8-bit
// PSNR per sample — see the table in the commit that added this test; before the unit
// convention every channel was 2.2-2.9x too bright.
TEST(CyclesMatch, RenderAgreesWithCyclesOnTheCornellSample) {
  if (!fs::exists(cornell_dir() / "cornell.gltf") || !fs::exists(cornell_dir() / "sample_0000.exr"))
    GTEST_SKIP() << "no Cycles sample at " << cornell_dir() << " (shared/samples/cycles-cornell beside the repository, "
                 << "or RAYFOLD_SHARED_DIR)";
  test::ScratchDir dir;
  const fs::path space = write_cornell_space(dir.path());
  const fs::path work = dir / "work";
  std::string output;
  ASSERT_EQ(test::run_command(fmt::format("{} render {} --work {} --spp {}", test::program("rayfold-compile").string(),
                                          space.string(), work.string(), kSpp),
                              &output),
            0)
      << output;

  for (int i = 0; i < 8; ++i) {
    SCOPED_TRACE(fmt::format("sample {}", i));
    const Image ours = read_gold_layers(work / "samples" / std::to_string(i) / "gold.exr").combined;
    const Image cycles =
        read_exr(cornell_dir() / fmt::format("sample_{:04}.exr", i)).parts.at(0).layer_rgba("ViewLayer.Combined", "RGBA");
    ASSERT_EQ(ours.width(), cycles.width());
    ASSERT_EQ(ours.height(), cycles.height());
    const glm::dvec3 m_ours = frame_mean(ours), m_cycles = frame_mean(cycles);
    const glm::dvec3 ratio = m_ours / m_cycles;
    const double psnr = psnr_db(display_8bit(ours), display_8bit(cycles));
    std::printf("sample %d: mean ours %.4f %.4f %.4f, Cycles %.4f %.4f %.4f, ratio %.3f %.3f %.3f, PSNR %.2f dB\n", i,
                m_ours.r, m_ours.g, m_ours.b, m_cycles.r, m_cycles.g, m_cycles.b, ratio.r, ratio.g, ratio.b, psnr);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(ratio[c], 1.0, 0.05) << "channel " << "RGB"[c];
    EXPECT_GE(psnr, 30.0);
  }
}

}  // namespace rayfold
