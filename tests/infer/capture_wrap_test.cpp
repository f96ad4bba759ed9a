// Capture along a repeating texture dimension (docs/design.md, "Charts" and "Rendering matrix and capture"): a
// chart that keeps the period of u samples with repeat addressing, so footprints at the seam mix
// the texture's first and last columns, and A must still predict the real render.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include <fmt/format.h>
#include <glm/gtc/quaternion.hpp>

#include "engine/infer/texel_id_capture.h"
#include "tests/infer/capture_check.h"
#include "tests/support/test_meshes.h"
#include "tests/support/vulkan_fixture.h"

namespace rayfold {
namespace {

// The cylinder at the origin and an eye on +X looking at it: the seam runs down the middle of
// the image, and the silhouettes on either side give grazing, anisotropic footprints along u.
Scene cylinder_scene() {
  Scene scene;
  scene.nodes.resize(2);
  scene.nodes[0].name = "cylinder";
  scene.nodes[1].name = "camera";
  const glm::vec3 eye(3.0f, 0.6f, 0.0f);
  scene.nodes[1].translation = eye;
  scene.nodes[1].rotation = glm::quatLookAt(glm::normalize(-eye), glm::vec3(0, 1, 0));
  scene.objects.push_back({.name = "cylinder", .node = 0, .material = -1, .mesh = test::cylinder_mesh(64, 4)});
  scene.cameras.push_back({.name = "camera", .node = 1, .yfov = 0.5f, .znear = 0.05f});
  scene.update_world_transforms();
  return scene;
}

struct Case {
  gpu::FilterMode filter;
  uint32_t texture_size;
  // v repeats too: the tube's rims then mix the first and last rows, as a torus's would.
  bool repeat_v = false;
};

std::string case_name(const testing::TestParamInfo<Case>& info) {
  return std::string(gpu::to_string(info.param.filter)) + std::to_string(info.param.texture_size) +
         (info.param.repeat_v ? "RepeatUV" : "RepeatU");
}

// Rows whose texels on one level include both its first and its last column: footprints that
// cross the seam, which only repeat addressing produces (levels narrower than 8 are left out,
// where any footprint spans the whole width).
size_t rows_across_the_seam(const RenderingMatrix& A) {
  const TexelLayout& t = A.texels;
  size_t count = 0;
  for (size_t r = 0; r < A.rows(); ++r) {
    std::vector<uint8_t> seen(t.levels, 0);  // bit 0: first column, bit 1: last column
    for (uint32_t e = A.row_start[r]; e < A.row_start[r + 1]; ++e) {
      const uint32_t c = A.column[e];
      const auto level = static_cast<uint32_t>(std::upper_bound(t.level_offset.begin(), t.level_offset.end(), c) -
                                               t.level_offset.begin() - 1);
      const uint32_t w = t.level_width(level), x = (c - t.level_offset[level]) % w;
      if (w < 8) continue;
      if (x == 0) seen[level] |= 1;
      if (x == w - 1) seen[level] |= 2;
    }
    if (std::find(seen.begin(), seen.end(), uint8_t{3}) != seen.end()) ++count;
  }
  return count;
}

class WrappingCapture : public test::VulkanTest, public testing::WithParamInterface<Case> {};

TEST_P(WrappingCapture, RenderEqualsAxAcrossTheSeam) {
  const Case c = GetParam();
  const Scene scene = cylinder_scene();
  TexelIdCapture capture(context(), scene);
  const CaptureRequest request{.object = 0,
                               .texture_width = c.texture_size,
                               .texture_height = c.texture_size,
                               .filter = c.filter,
                               .image_width = 160,
                               .image_height = 120,
                               .address_u = gpu::AddressMode::Repeat,
                               .address_v = c.repeat_v ? gpu::AddressMode::Repeat : gpu::AddressMode::Clamp};
  CaptureStats stats;
  const RenderingMatrix A = capture.capture(scene, scene.cameras[0], request, &stats);
  RecordProperty("renderings", std::to_string(stats.renderings));
  RecordProperty("spacing", fmt::format("{}x{}", stats.spacing_x, stats.spacing_y));
  RecordProperty("nonzeros", std::to_string(A.nonzeros()));
  ASSERT_GT(A.rows(), 1000u);
  // Three probes to a pass along u, which repeats: every 8th texel, the cell tiling the period.
  if (c.filter == gpu::FilterMode::Trilinear) {
    // Along v every 8th texel where it repeats, every 6th where it is clamped; every 3rd level,
    // the passes of a level phase run where some pixel reads its levels (after one render that
    // tells which).
    const uint32_t per_phase = c.repeat_v ? 24u : 18u;
    EXPECT_EQ((stats.renderings - 1) % per_phase, 0u) << stats.renderings;
    EXPECT_GE(stats.renderings, 1 + per_phase);
    EXPECT_LE(stats.renderings, 1 + 3 * per_phase);
  }
  if (c.filter == gpu::FilterMode::Bilinear) {
    EXPECT_EQ(stats.renderings, c.repeat_v ? 12u : 9u);  // along v every 4th texel where it repeats, 3rd otherwise
  }
  // The spacing along a repeating axis tiles the texture's period.
  EXPECT_EQ(c.texture_size % stats.spacing_x, 0u);
  if (c.repeat_v) {
    EXPECT_EQ(c.texture_size % stats.spacing_y, 0u);
  }
  const size_t seam_rows = rows_across_the_seam(A);
  RecordProperty("seam_rows", std::to_string(seam_rows));
  EXPECT_GT(seam_rows, 20u) << "the view must put footprints across the seam";

  test::expect_conformant_capture(capture, scene, request, A);
}

// The cylinder's silhouette pixels, grazing, need a wider spacing than the rest: their pass set
// is two thin columns of pixels at the sides of its rectangle, and shades their quads alone. Same
// rows as one pass set wide enough for every pixel, which covers the whole rectangle.
using SilhouettePixels = test::VulkanTest;

TEST_F(SilhouettePixels, CapturedInTheirQuadsAloneHaveThePlainSchemesRows) {
  const Scene scene = cylinder_scene();
  TexelIdCapture capture(context(), scene);
  CaptureRequest request{.object = 0,
                         .texture_width = 256,
                         .texture_height = 256,
                         .filter = gpu::FilterMode::Anisotropic,
                         .image_width = 160,
                         .image_height = 120,
                         .address_u = gpu::AddressMode::Repeat};
  CaptureStats by_spacing_stats, plain_stats;
  const RenderingMatrix by_spacing = capture.capture(scene, scene.cameras[0], request, &by_spacing_stats);
  request.first_spacing = 64;
  const RenderingMatrix plain = capture.capture(scene, scene.cameras[0], request, &plain_stats);
  RecordProperty("masked_sets", fmt::format("{} of {}", by_spacing_stats.masked_sets, by_spacing_stats.pass_sets));
  ASSERT_GT(plain.rows(), 1000u);
  ASSERT_EQ(plain_stats.masked_sets, 0u) << "one set over the whole object is not sparse";
  EXPECT_GT(by_spacing_stats.masked_sets, 0u);
  test::expect_same_rows(by_spacing, plain);
}

INSTANTIATE_TEST_SUITE_P(Filters, WrappingCapture,
                         testing::Values(Case{gpu::FilterMode::Bilinear, 64}, Case{gpu::FilterMode::Bilinear, 256},
                                         Case{gpu::FilterMode::Trilinear, 64}, Case{gpu::FilterMode::Trilinear, 256},
                                         Case{gpu::FilterMode::Anisotropic, 64},
                                         Case{gpu::FilterMode::Anisotropic, 256},
                                         Case{gpu::FilterMode::Bilinear, 64, true},
                                         Case{gpu::FilterMode::Trilinear, 64, true},
                                         Case{gpu::FilterMode::Anisotropic, 64, true}),
                         case_name);

}  // namespace
}  // namespace rayfold
