// Rendering-matrix capture along a repeating texture dimension (DESIGN.md sections 5 and 6): a
// chart that keeps the period of u samples with repeat addressing, so footprints at the seam mix
// the texture's first and last columns, and A must still predict the real render.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <fmt/format.h>
#include <glm/gtc/quaternion.hpp>

#include "engine/infer/texel_id_capture.h"
#include "tests/gpu/vulkan_fixture.h"

namespace rayfold {
namespace {

// Radius 0.5, height 1 around +Y; u = angle / 2π from +X towards +Z with the seam (u = 0 and
// u = 1 at the same, duplicated vertices) at +X, v along the height. (As in chart_test.cpp.)
Mesh cylinder_mesh(int segments, int rings) {
  Mesh m;
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i <= segments; ++i) {
      const double t = 2 * std::numbers::pi * i / segments;
      m.positions.push_back({float(0.5 * std::cos(t)), float(double(j) / rings - 0.5), float(0.5 * std::sin(t))});
      m.normals.push_back({float(std::cos(t)), 0, float(std::sin(t))});
      m.uvs.push_back({float(i) / segments, float(j) / rings});
    }
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i) {
      const uint32_t a = j * (segments + 1) + i, b = a + 1, c = a + segments + 1, d = c + 1;
      m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
    }
  return m;
}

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
  scene.objects.push_back({.name = "cylinder", .node = 0, .material = -1, .mesh = cylinder_mesh(64, 4)});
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
  if (c.filter == gpu::FilterMode::Trilinear) {
    // Every 8th texel along a repeating axis, every 6th along a clamped one, every 3rd level.
    EXPECT_EQ(stats.renderings, c.repeat_v ? 192u : 144u);
  }
  if (c.filter == gpu::FilterMode::Bilinear) {
    EXPECT_EQ(stats.renderings, c.repeat_v ? 16u : 12u);  // every 4th texel along a repeating axis, 3rd otherwise
  }
  // The spacing along a repeating axis tiles the texture's period.
  EXPECT_EQ(c.texture_size % stats.spacing_x, 0u);
  if (c.repeat_v) {
    EXPECT_EQ(c.texture_size % stats.spacing_y, 0u);
  }
  const size_t seam_rows = rows_across_the_seam(A);
  RecordProperty("seam_rows", std::to_string(seam_rows));
  EXPECT_GT(seam_rows, 20u) << "the view must put footprints across the seam";

  double worst_sum = 0;
  for (size_t r = 0; r < A.rows(); ++r) {
    double sum = 0;
    for (uint32_t e = A.row_start[r]; e < A.row_start[r + 1]; ++e) {
      EXPECT_GT(A.weight[e], 0.0f);
      sum += A.weight[e];
    }
    worst_sum = std::max(worst_sum, std::abs(sum - 1.0));
  }
  EXPECT_LT(worst_sum, 1e-5);

  // A fresh random texture every run (seeded from the device, printed for reproduction).
  const auto seed = static_cast<uint32_t>(std::random_device{}());
  SCOPED_TRACE("texture seed " + std::to_string(seed));
  std::printf("texture seed %u\n", seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  std::vector<glm::vec4> x(A.texels.texel_count());
  for (auto& t : x) t = {uniform(rng), uniform(rng), uniform(rng), uniform(rng)};
  const Image rendered = capture.render_textured(scene, scene.cameras[0], request, x);

  double worst = 0;
  std::vector<bool> is_row(size_t{request.image_width} * request.image_height, false);
  for (int channel = 0; channel < 4; ++channel) {
    std::vector<float> xc(x.size());
    for (size_t i = 0; i < x.size(); ++i) xc[i] = x[i][channel];
    const std::vector<float> b = A.multiply(xc);
    for (size_t r = 0; r < A.rows(); ++r) {
      is_row[A.row_pixel[r]] = true;
      const uint32_t px = A.row_pixel[r] % request.image_width, py = A.row_pixel[r] / request.image_width;
      worst = std::max(worst, std::abs(double(rendered.at(int(px), int(py))[channel]) - b[r]));
    }
  }
  RecordProperty("max_abs_error", fmt::format("{:.3g}", worst));
  EXPECT_LE(worst, 1e-4);
  int stray = 0;
  for (size_t p = 0; p < is_row.size(); ++p) {
    const glm::vec4 v = rendered.pixels()[p];
    if (!is_row[p] && (v.x != 0 || v.y != 0 || v.z != 0 || v.w != 0)) ++stray;
  }
  EXPECT_EQ(stray, 0);
}

INSTANTIATE_TEST_SUITE_P(Filters, WrappingCapture,
                         testing::Values(Case{gpu::FilterMode::Bilinear, 64}, Case{gpu::FilterMode::Bilinear, 256},
                                         Case{gpu::FilterMode::Trilinear, 64}, Case{gpu::FilterMode::Trilinear, 256},
                                         Case{gpu::FilterMode::Anisotropic, 64}, Case{gpu::FilterMode::Anisotropic, 256},
                                         Case{gpu::FilterMode::Bilinear, 64, true}, Case{gpu::FilterMode::Trilinear, 64, true},
                                         Case{gpu::FilterMode::Anisotropic, 64, true}),
                         case_name);

}  // namespace
}  // namespace rayfold
