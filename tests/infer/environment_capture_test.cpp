// Environment-map capture (engine/infer/environment_capture.h): a mirror sphere's rendering
// matrix over a cube map, captured through lavapipe's own seamless cube filtering, predicts the
// sphere rendered through that map with random texels (A·x = render), seams and every level
// included, for box and ellipsoid impostors and a MIP bias.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "engine/image/cube_map.h"
#include "engine/infer/environment_capture.h"
#include "engine/infer/least_squares.h"
#include "engine/infer/regularized_system.h"
#include "tests/infer/capture_check.h"
#include "tests/support/test_scenes.h"
#include "tests/support/vulkan_fixture.h"

namespace rayfold {
namespace {

// A UV sphere of radius `radius` with smooth (vertex) normals: its reflections sweep every
// direction, so every face of the map and every edge between faces is seen.
Mesh smooth_sphere(float radius, int segments, int rings) {
  Mesh mesh;
  for (int j = 0; j <= rings; ++j) {
    const float theta = std::numbers::pi_v<float> * float(j) / float(rings);
    for (int i = 0; i <= segments; ++i) {
      const float phi = 2.0f * std::numbers::pi_v<float> * float(i) / float(segments);
      const glm::vec3 n(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
      mesh.positions.push_back(radius * n);
      mesh.normals.push_back(n);
      mesh.uvs.emplace_back(float(i) / float(segments), float(j) / float(rings));
    }
  }
  const auto at = [&](int i, int j) { return uint32_t(j * (segments + 1) + i); };
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i)
      for (uint32_t v : {at(i, j), at(i, j + 1), at(i + 1, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1)})
        mesh.indices.push_back(v);
  return mesh;
}

struct Case {
  const char* name;
  ImpostorShape shape;
  float lod_bias;
  uint32_t face_size;
};

Scene mirror_scene() {
  Scene scene;
  test::add_object(scene, "ball", smooth_sphere(0.5f, 48, 24), test::mirror(),
                   glm::translate(glm::mat4(1.0f), {0.1f, 0.0f, 0.0f}));
  test::add_camera(scene, {0.3f, 0.4f, 2.2f}, {0.1f, 0.0f, 0.0f}, 0.55f);
  return scene;
}

EnvironmentCaptureRequest request_for(const Case& c) {
  EnvironmentCaptureRequest request;
  request.object = 0;
  request.face_size = c.face_size;
  request.lod_bias = c.lod_bias;
  request.image_width = 96;
  request.image_height = 72;
  if (c.shape == ImpostorShape::Box) {
    request.impostor = Impostor{ImpostorShape::Box, {0.0f, 0.5f, 0.0f}, {3.0f, 2.0f, 2.5f}, {0.2f, 0.3f, -0.1f}};
  } else {
    request.impostor = Impostor{ImpostorShape::Ellipsoid, {0.1f, 0.0f, 0.0f}, {0.8f, 0.6f, 0.7f}, {0.1f, 0.0f, 0.0f}};
  }
  return request;
}

class EnvironmentConformance : public test::VulkanTest, public testing::WithParamInterface<Case> {};

TEST_P(EnvironmentConformance, RenderEqualsAx) {
  const Scene scene = mirror_scene();
  const EnvironmentCaptureRequest request = request_for(GetParam());
  EnvironmentCapture capture(context(), scene);
  EnvironmentCaptureStats stats;
  const RenderingMatrix A = capture.capture(scene, scene.cameras[0], request, &stats);
  ASSERT_EQ(A.texels.faces, 6u);
  ASSERT_GT(A.rows(), 1500u);
  EXPECT_GE(stats.renderings, 6u * 36u * 3u);
  std::printf("%zu rows, %zu entries, %u passes in %u round(s), %u pixels captured again, %.2f s\n", A.rows(),
              A.nonzeros(), stats.renderings, stats.rounds, stats.recaptured_pixels, stats.seconds);

  // Rows are convex combinations, reading every face, and many read two or three faces at once:
  // the seams are in the test.
  double worst_sum = 0.0;
  std::set<uint32_t> faces_seen;
  size_t seam_rows = 0;
  const TexelLayout& layout = A.texels;
  const auto face_of = [&](uint32_t column) {
    uint32_t m = 0;
    while (m + 1 < layout.levels && column >= layout.level_offset[m + 1]) ++m;
    const uint32_t size = layout.level_width(m);
    return (column - layout.level_offset[m]) / (size * size);
  };
  for (size_t r = 0; r < A.rows(); ++r) {
    double sum = 0.0;
    std::set<uint32_t> faces;
    for (uint32_t e = A.row_start[r]; e < A.row_start[r + 1]; ++e) {
      ASSERT_GT(A.weight[e], 0.0f);
      sum += A.weight[e];
      faces.insert(face_of(A.column[e]));
    }
    worst_sum = std::max(worst_sum, std::abs(sum - 1.0));
    faces_seen.insert(faces.begin(), faces.end());
    seam_rows += faces.size() > 1;
  }
  EXPECT_LT(worst_sum, 1e-5);
  EXPECT_EQ(faces_seen.size(), 6u);
  EXPECT_GT(seam_rows, 20u) << "rows whose footprint crosses a cube edge";

  std::mt19937 rng(20261224);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  std::vector<glm::vec4> x(layout.texel_count());
  for (glm::vec4& t : x) t = {uniform(rng), uniform(rng), uniform(rng), uniform(rng)};
  const test::RenderAgreement agreement =
      test::compare_render(A, x, capture.render(scene, scene.cameras[0], request, x));
  RecordProperty("max_abs_error", std::to_string(agreement.worst_abs_error));
  EXPECT_LE(agreement.worst_abs_error, 1e-4) << "the render is A·x up to float rounding";
  EXPECT_EQ(agreement.stray_pixels, 0) << "every lit pixel is a row";
}

INSTANTIATE_TEST_SUITE_P(Impostors, EnvironmentConformance,
                         testing::Values(Case{"box16", ImpostorShape::Box, 0.0f, 16},
                                         Case{"ellipsoid32", ImpostorShape::Ellipsoid, 0.0f, 32},
                                         Case{"glossyBox16", ImpostorShape::Box, 1.5f, 16}),
                         [](const testing::TestParamInfo<Case>& info) { return std::string(info.param.name); });

// A cube map whose every level is the seam-aware bilinear prolongation of the next coarser one,
// from random 1×1 faces: the pyramidal term's own idea of a consistent chain, so that with
// b = A·x* the least-squares minimiser is x* itself (both terms vanish there).
std::vector<glm::vec3> consistent_cube_map(const TexelLayout& layout, uint32_t seed) {
  std::vector<glm::vec3> x(layout.texel_count());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uniform(0.1f, 0.9f);
  const uint32_t top = layout.levels - 1;
  for (uint32_t face = 0; face < kCubeFaces; ++face)
    x[layout.column(top, 0, 0, face)] = {uniform(rng), uniform(rng), uniform(rng)};
  for (uint32_t level = top; level-- > 0;) {
    const uint32_t n = layout.level_width(level), cn = layout.level_width(level + 1);
    for (uint32_t face = 0; face < kCubeFaces; ++face)
      for (uint32_t y = 0; y < n; ++y)
        for (uint32_t xi = 0; xi < n; ++xi) {
          const ProlongationTap tx = cube_prolongation_tap(xi, n, cn), ty = cube_prolongation_tap(y, n, cn);
          glm::vec3 v(0.0f);
          for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i) {
              const CubeTexel t = cube_texel(face, cn, tx.signed_index(i), ty.signed_index(j));
              v += tx.weight[i] * ty.weight[j] * x[layout.column(level + 1, t.x, t.y, t.face)];
            }
          x[layout.column(level, xi, y, face)] = v;
        }
  }
  return x;
}

class EnvironmentSolve : public test::VulkanTest {};

TEST_F(EnvironmentSolve, RecoversAConsistentCubeMapFromItsRender) {
  const Scene scene = mirror_scene();
  const EnvironmentCaptureRequest request = request_for(Case{"box16", ImpostorShape::Box, 0.0f, 16});
  EnvironmentCapture capture(context(), scene);
  const RenderingMatrix A = capture.capture(scene, scene.cameras[0], request);
  const std::vector<glm::vec3> truth = consistent_cube_map(A.texels, 7);
  const std::vector<glm::vec3> b = A.multiply(truth);
  SolveSettings settings;
  settings.tolerance = 1e-6f;
  // The range penalty's passes pin a channel that a loose pass once found out of range to that
  // bound; a weakly held coarse texel can be pinned so while its value lies inside. The truth here
  // lies in the range, and the system, not that penalty, is what this test is about.
  settings.range = false;
  settings.max_iterations = 2000;
  const SolveResult solved = solve_textures(context(), A, b, settings);
  ASSERT_EQ(solved.texels.size(), truth.size());
  // The texels the render reads: those the data determine (the others only the pyramidal term
  // holds, weakly, and CG's tolerance does not bound them).
  std::vector<bool> seen(truth.size(), false);
  for (uint32_t c : A.column) seen[c] = true;
  double worst = 0.0;
  size_t compared = 0;
  for (size_t c = 0; c < truth.size(); ++c) {
    if (!seen[c]) continue;
    ++compared;
    for (int k = 0; k < 3; ++k) worst = std::max(worst, double(std::abs(solved.texels[c][k] - truth[c][k])));
  }
  const std::vector<glm::vec3> rendered = A.multiply(solved.texels);
  double render_error = 0.0;
  for (size_t r = 0; r < b.size(); ++r) render_error = std::max(render_error, double(glm::length(rendered[r] - b[r])));
  std::printf(
      "cube map of %zu texels (%zu seen) recovered in %d CG iterations: worst seen texel error %.2e, worst "
      "pixel error %.2e\n",
      truth.size(), compared, solved.iterations, worst, render_error);
  EXPECT_GT(compared, truth.size() / 3);
  EXPECT_LE(worst, 1e-3) << "every texel the views read, on every face and level";
  EXPECT_LE(render_error, 1e-3);
}

TEST(CubeTexelLayout, FacesFollowEachOtherWithinALevel) {
  const TexelLayout layout = TexelLayout::cube_chain(8);
  EXPECT_EQ(layout.levels, 4u);
  EXPECT_EQ(layout.texel_count(), 6u * (64u + 16u + 4u + 1u));
  EXPECT_EQ(layout.column(0, 3, 2, 1), 64u + 2u * 8u + 3u);
  EXPECT_EQ(layout.column(1, 0, 0, 2), 6u * 64u + 2u * 16u);
  EXPECT_EQ(layout.column(3, 0, 0, 5), layout.texel_count() - 1u);
}

TEST(CubeTexel, EdgesCarryOntoTheAdjacentFaceAsSeamlessFilteringReadsIt) {
  // Past +X's left edge (sc = −z grows to the left... s = 0 is +z) lies +Z's right edge.
  const CubeTexel left = cube_texel(0, 8, -1, 3);
  EXPECT_EQ(left.face, 4u);
  EXPECT_EQ(left.x, 7u);
  EXPECT_EQ(left.y, 3u);
  // Every face's every edge texel, carried out and back, is where it began.
  for (uint32_t face = 0; face < kCubeFaces; ++face)
    for (int64_t i = 0; i < 8; ++i)
      for (const auto& [x, y, dx, dy] :
           {std::array<int64_t, 4>{-1, i, 1, 0}, {8, i, -1, 0}, {i, -1, 0, 1}, {i, 8, 0, -1}}) {
        const CubeTexel out = cube_texel(face, 8, x, y);
        ASSERT_NE(out.face, face);
        ASSERT_NE(out.face / 2, face / 2) << "an adjacent face, never the opposite one";
        // The texel just inside this face, seen from the neighbour, is one step past its edge.
        const glm::dvec3 inside =
            cube_face_point(face, (double(x + dx) + 0.5) / 4.0 - 1.0, (double(y + dy) + 0.5) / 4.0 - 1.0);
        const glm::dvec3 there = cube_face_point(out.face, (out.x + 0.5) / 4.0 - 1.0, (out.y + 0.5) / 4.0 - 1.0);
        EXPECT_NEAR(glm::length(glm::normalize(inside) - glm::normalize(there)), 0.0, 0.45)
            << "neighbouring texel centres across the edge";
        EXPECT_EQ(cube_face_of(there), out.face);
      }
  const CubeTexel corner = cube_texel(2, 4, -1, 4);
  EXPECT_EQ(corner.face, 2u);
  EXPECT_EQ(corner.x, 0u);
  EXPECT_EQ(corner.y, 3u);
}

}  // namespace
}  // namespace rayfold
