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
#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>

#include "engine/image/color.h"
#include "engine/image/exr.h"
#include "engine/image/metrics.h"
#include "engine/trace/gold_layers.h"
#include "tests/support/shared_sample.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {
namespace fs = std::filesystem;

constexpr int kWidth = 160, kHeight = 120;
constexpr int kSpp = 64;  // the Cycles renders' own sample count

using test::cornell_dir;
using test::write_cornell_space;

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

// Measured (RelWithDebInfo build, 64 spp, the default seed), ours / Cycles per-channel frame mean
// and 8-bit PSNR:
//
//   sample   R      G      B      PSNR       (before the unit convention: 5.8-6.0, 5.5-5.7, 4.9-5.2; 10.2-10.4 dB)
//   0        0.921  0.930  0.934  33.5 dB
//   3        0.923  0.930  0.935  33.9 dB
//   4        0.921  0.929  0.934  33.1 dB
//   7        0.925  0.931  0.936  33.3 dB
//
// The remaining 6-8 % is a named BSDF difference, not units: Blender 3.4's Principled BSDF has
// Disney's diffuse with retro-reflection and keeps the specular Fresnel in the diffuse, where
// ours is glTF's Lambert × (1 − F) (docs/layers.md, Units). Rendering with Cycles' principled
// diffuse in place of ours (an experiment, not kept) gave ratios 1.002-1.010 on samples 0 and 5,
// and the Fresnel factor alone 0.967-0.973. So the mean is held to [0.89, 1.05]: 5 % above, and
// below far enough for that difference; a unit error (683, 4π) is far outside either way.
constexpr double kMinRatio = 0.89, kMaxRatio = 1.05;
constexpr double kMinPsnr = 30.0;

TEST(CyclesMatch, RenderAgreesWithCyclesOnTheCornellSample) {
  RAYFOLD_NEED_SHARED_SAMPLE(cornell_dir() / "cornell.gltf");
  RAYFOLD_NEED_SHARED_SAMPLE(cornell_dir() / "sample_0000.exr");
  test::ScratchDir dir;
  const fs::path space = write_cornell_space(dir.path());
  const fs::path work = dir / "work";
  std::string output;
  ASSERT_EQ(test::run_command(fmt::format("{} render {} --work {} --spp {} --samples 0,3,4,7",
                                          test::program("rayfold-compile").string(), space.string(), work.string(),
                                          kSpp),
                              &output),
            0)
      << output;

  for (int i : {0, 3, 4, 7}) {  // the corners of the orbit × lift space
    SCOPED_TRACE(fmt::format("sample {}", i));
    const Image ours = read_gold_layers(work / "samples" / std::to_string(i) / "gold.exr").combined;
    const Image cycles = read_exr(cornell_dir() / fmt::format("sample_{:04}.exr", i))
                             .parts.at(0)
                             .layer_rgba("ViewLayer.Combined", "RGBA");
    ASSERT_EQ(ours.width(), cycles.width());
    ASSERT_EQ(ours.height(), cycles.height());
    const glm::dvec3 m_ours = frame_mean(ours), m_cycles = frame_mean(cycles);
    const glm::dvec3 ratio = m_ours / m_cycles;
    const double psnr = psnr_db(display_8bit(ours), display_8bit(cycles));
    std::printf("sample %d: mean ours %.4f %.4f %.4f, Cycles %.4f %.4f %.4f, ratio %.3f %.3f %.3f, PSNR %.2f dB\n", i,
                m_ours.r, m_ours.g, m_ours.b, m_cycles.r, m_cycles.g, m_cycles.b, ratio.r, ratio.g, ratio.b, psnr);
    for (int c = 0; c < 3; ++c) {
      EXPECT_GE(ratio[c], kMinRatio) << "channel "
                                     << "RGB"[c] << " darker than Cycles";
      EXPECT_LE(ratio[c], kMaxRatio) << "channel "
                                     << "RGB"[c] << " brighter than Cycles";
    }
    EXPECT_GE(psnr, kMinPsnr);
  }
}

}  // namespace rayfold
