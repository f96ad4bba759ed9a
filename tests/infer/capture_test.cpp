// Texture inference's central conformance test (docs/design.md, "Rendering matrix and capture"): the rendering matrix
// captured by texel identifiers predicts what the real pipeline renders for any texture x.

#include <cmath>
#include <cstdio>
#include <random>

#include <fmt/format.h>
#include <glm/gtc/quaternion.hpp>

#include "engine/infer/display_filter.h"
#include "engine/infer/texel_id_capture.h"
#include "tests/infer/capture_check.h"
#include "tests/support/vulkan_fixture.h"

namespace rayfold {
namespace {

// A 2 m × 2 m floor quad (uv over [0,1]²) and a small box hovering over part of it, which
// occludes some of the floor so the depth pre-pass must keep those pixels out of A.
Scene floor_scene(bool grazing) {
  Scene scene;
  Mesh floor;
  floor.positions = {{-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1}};
  floor.normals.assign(4, {0, 1, 0});
  floor.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  floor.indices = {0, 2, 1, 0, 3, 2};
  Mesh box;
  box.positions = {{-0.2f, 0.1f, -0.2f}, {0.2f, 0.1f, -0.2f}, {0.2f, 0.1f, 0.2f}, {-0.2f, 0.1f, 0.2f}};
  box.normals.assign(4, {0, 1, 0});
  box.uvs = floor.uvs;
  box.indices = floor.indices;

  scene.nodes.resize(3);
  scene.nodes[0].name = "floor";
  scene.nodes[1].name = "box";
  scene.nodes[1].translation = {0.3f, 0.0f, 0.2f};
  scene.nodes[2].name = "camera";
  if (grazing) {
    // Eye 0.25 m above the floor looking across it: strongly anisotropic footprints.
    scene.nodes[2].translation = {0.0f, 0.25f, 1.6f};
    scene.nodes[2].rotation = glm::angleAxis(glm::radians(-12.0f), glm::vec3(1, 0, 0));
  } else {
    scene.nodes[2].translation = {0.0f, 2.2f, 0.0f};
    scene.nodes[2].rotation = glm::angleAxis(glm::radians(-90.0f), glm::vec3(1, 0, 0));
  }
  scene.objects.push_back({.name = "floor", .node = 0, .material = -1, .mesh = floor});
  scene.objects.push_back({.name = "box", .node = 1, .material = -1, .mesh = box});
  scene.cameras.push_back(
      {.name = "camera", .node = 2, .yfov = 0.9f, .aspect_ratio = 0.0f, .znear = 0.05f, .zfar = 0.0f});
  scene.update_world_transforms();
  return scene;
}

struct Case {
  gpu::FilterMode filter;
  bool grazing;
  uint32_t texture_size;
};

std::string case_name(const testing::TestParamInfo<Case>& info) {
  return std::string(gpu::to_string(info.param.filter)) + (info.param.grazing ? "Grazing" : "Frontal") +
         std::to_string(info.param.texture_size);
}

class CaptureConformance : public test::VulkanTest, public testing::WithParamInterface<Case> {};

TEST_P(CaptureConformance, RenderEqualsAx) {
  const Case c = GetParam();
  const Scene scene = floor_scene(c.grazing);
  TexelIdCapture capture(context(), scene);
  const CaptureRequest request{.object = 0,
                               .texture_width = c.texture_size,
                               .texture_height = c.texture_size,
                               .filter = c.filter,
                               .image_width = 160,
                               .image_height = 120};
  CaptureStats stats;
  const RenderingMatrix A = capture.capture(scene, scene.cameras[0], request, &stats);
  RecordProperty("renderings", std::to_string(stats.renderings));
  RecordProperty("nonzeros", std::to_string(A.nonzeros()));
  ASSERT_GT(A.rows(), 1000u);
  // Three probes to a pass: every 8th texel along x, every 6th along y, every 3rd level for
  // trilinear (18 passes a level phase, run only for the phases whose levels some pixel reads,
  // after one render that tells which: the frontal view magnifies a 64² texture, so every pixel
  // reads level 0 alone, one phase, and blends levels 0 and 1 of a 512² one, two phases; the
  // grazing view blends down the chain, all three); every 5th and 3rd for bilinear.
  if (c.filter == gpu::FilterMode::Trilinear) {
    const uint32_t phases = c.grazing ? 3 : c.texture_size <= 64 ? 1 : 2;
    EXPECT_EQ(stats.renderings, 1 + phases * 18);
  }
  if (c.filter == gpu::FilterMode::Bilinear) {
    EXPECT_EQ(stats.renderings, 6u);
  }

  test::expect_conformant_capture(capture, scene, request, A);
}

// Three probes to a pass find exactly the rows one probe to a pass finds: the same sampler weights,
// reported in another channel.
class ClusteredProbes : public test::VulkanTest, public testing::WithParamInterface<Case> {};

TEST_P(ClusteredProbes, HaveThePlainSchemesRows) {
  const Case c = GetParam();
  const Scene scene = floor_scene(c.grazing);
  TexelIdCapture capture(context(), scene);
  CaptureRequest request{.object = 0,
                         .texture_width = c.texture_size,
                         .texture_height = c.texture_size,
                         .filter = c.filter,
                         .image_width = 160,
                         .image_height = 120};
  CaptureStats clustered_stats, plain_stats;
  const RenderingMatrix clustered = capture.capture(scene, scene.cameras[0], request, &clustered_stats);
  request.clustered_probes = false;
  const RenderingMatrix plain = capture.capture(scene, scene.cameras[0], request, &plain_stats);
  RecordProperty("renderings",
                 fmt::format("{} clustered, {} plain", clustered_stats.renderings, plain_stats.renderings));
  ASSERT_GT(plain.rows(), 1000u);
  // Plain probes: 36 passes a trilinear level phase (every 6th texel both ways), 9 bilinear.
  if (c.filter == gpu::FilterMode::Trilinear)
    EXPECT_EQ((plain_stats.renderings - 1) % 36, 0u) << plain_stats.renderings;
  else EXPECT_EQ(plain_stats.renderings, 9u);
  EXPECT_LT(clustered_stats.renderings, plain_stats.renderings);
  test::expect_same_rows(clustered, plain);
}

// Anisotropic footprints wider than the first pass set's spacing are captured again in sets of
// their own, over their rectangle only; their rows must be those of the plain scheme, where one
// pass set is wide enough for every pixel (32 texels here). A first spacing of 3 texels on the
// grazing floor puts every stretched footprint through the split path.
using WideFootprints = test::VulkanTest;

CaptureRequest grazing_anisotropic_request() {
  return {.object = 0,
          .texture_width = 64,
          .texture_height = 64,
          .filter = gpu::FilterMode::Anisotropic,
          .image_width = 160,
          .image_height = 120};
}

TEST_F(WideFootprints, PixelsCapturedInTheirOwnPassSetHaveThePlainSchemesRows) {
  const Scene scene = floor_scene(/*grazing=*/true);
  TexelIdCapture capture(context(), scene);
  CaptureRequest request = grazing_anisotropic_request();
  CaptureStats plain_stats, split_stats;
  request.first_spacing = 32;
  const RenderingMatrix plain = capture.capture(scene, scene.cameras[0], request, &plain_stats);
  request.first_spacing = 3;
  const RenderingMatrix split = capture.capture(scene, scene.cameras[0], request, &split_stats);
  RecordProperty("wide_pixels", std::to_string(split_stats.wide_pixels));
  RecordProperty("renderings", fmt::format("{} plain, {} split", plain_stats.renderings, split_stats.renderings));
  ASSERT_EQ(plain_stats.wide_pixels, 0u) << "the plain capture itself split its pixels";
  ASSERT_GT(split_stats.wide_pixels, 0u) << "no footprint was wider than 3 texels: the test tests nothing";
  ASSERT_LT(split_stats.wide_pixels, split.rows());
  test::expect_same_rows(split, plain);
  test::expect_conformant_capture(capture, scene, request, split);
}

// By default pixels are captured in pass sets by the spacing their own footprint needs: the grazing
// floor's far pixels, stretched over many texels, in wide sets, the near ones in narrow sets. Same
// rows as the plain scheme, in fewer passes than its 32×32.
TEST_F(WideFootprints, PassSetsBySpacingHaveThePlainSchemesRowsInFewerPasses) {
  const Scene scene = floor_scene(/*grazing=*/true);
  TexelIdCapture capture(context(), scene);
  // Large enough on screen that the wide footprints' passes cost more over the whole floor than
  // sets of their own do.
  CaptureRequest request = grazing_anisotropic_request();
  request.image_width = 640, request.image_height = 480;
  CaptureStats plain_stats, tiered_stats;
  request.first_spacing = 32;
  const RenderingMatrix plain = capture.capture(scene, scene.cameras[0], request, &plain_stats);
  request.first_spacing = 0;
  const RenderingMatrix tiered = capture.capture(scene, scene.cameras[0], request, &tiered_stats);
  RecordProperty("renderings", fmt::format("{} plain, {} in {} sets", plain_stats.renderings, tiered_stats.renderings,
                                           tiered_stats.pass_sets));
  ASSERT_GE(tiered_stats.pass_sets, 2u) << "every footprint needed one spacing: the test tests nothing";
  EXPECT_LT(tiered_stats.renderings, plain_stats.renderings);
  test::expect_same_rows(tiered, plain);
  test::expect_conformant_capture(capture, scene, request, tiered);
}

// The anisotropic pass sets probe two texels side by side a pass (R and B, their cell named in G
// among the pass's cells and checked in A): the rows are bit for bit those of one probe a pass,
// whether the texture clamps or repeats, in fewer passes.
TEST_F(WideFootprints, PairedProbesHaveTheSingleProbesRowsInFewerPasses) {
  const Scene scene = floor_scene(/*grazing=*/true);
  TexelIdCapture capture(context(), scene);
  for (const gpu::AddressMode u : {gpu::AddressMode::Clamp, gpu::AddressMode::Repeat}) {
    SCOPED_TRACE(u == gpu::AddressMode::Clamp ? "clamped" : "repeating along u");
    CaptureRequest request = grazing_anisotropic_request();
    request.address_u = u;
    CaptureStats paired_stats, single_stats;
    const RenderingMatrix paired = capture.capture(scene, scene.cameras[0], request, &paired_stats);
    request.clustered_probes = false;
    const RenderingMatrix single = capture.capture(scene, scene.cameras[0], request, &single_stats);
    RecordProperty(u == gpu::AddressMode::Clamp ? "renderings_clamped" : "renderings_repeating",
                   fmt::format("{} paired, {} single", paired_stats.renderings, single_stats.renderings));
    ASSERT_GT(single.rows(), 1000u);
    // Two probes a pass in every set but the few whose cells outnumber the paired names: well
    // under three quarters of the passes.
    EXPECT_LT(paired_stats.renderings, single_stats.renderings * 3 / 4);
    test::expect_same_rows(paired, single);
  }
}

// Captured at 2× and filtered to display pixels, A still predicts the render — now the render
// filtered with the segmentation's Gaussian and divided by coverage, as gold layers are.
using DisplayFilter = test::VulkanTest;

TEST_F(DisplayFilter, FilteredMatrixPredictsTheFilteredRender) {
  const Scene scene = floor_scene(/*grazing=*/true);
  TexelIdCapture capture(context(), scene);
  const CaptureRequest request{.object = 0,
                               .texture_width = 64,
                               .texture_height = 64,
                               .filter = gpu::FilterMode::Trilinear,
                               .image_width = 160,
                               .image_height = 120};
  const RenderingMatrix fine = capture.capture(scene, scene.cameras[0], request);
  const PixelFilter filter;
  std::vector<float> coverage;
  const RenderingMatrix A =
      filter_to_display(fine, filter, {.supersampling = 2, .coverage_threshold = 0.5f}, &coverage);
  ASSERT_GT(A.rows(), 500u);
  // A display pixel spans 2×2 capture pixels; the 0.5 coverage threshold keeps about as many
  // silhouette pixels as it drops.
  EXPECT_NEAR(double(A.rows()), fine.rows() / 4.0, fine.rows() / 4.0 * 0.1);

  std::mt19937 rng(99);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  std::vector<glm::vec4> x(A.texels.texel_count());
  for (auto& t : x) t = {uniform(rng), uniform(rng), uniform(rng), 1.0f};
  const Image rendered = capture.render_textured(scene, scene.cameras[0], request, x);
  std::vector<bool> mask(rendered.pixel_count(), false);
  for (uint32_t p : fine.row_pixel) mask[p] = true;
  const Image filtered = filter_image_to_display(rendered, mask, filter, 2);

  double worst = 0, worst_sum = 0;
  std::vector<float> xr(x.size());
  for (size_t i = 0; i < x.size(); ++i) xr[i] = x[i].x;
  const std::vector<float> b = A.multiply(xr);
  for (size_t r = 0; r < A.rows(); ++r) {
    const uint32_t p = A.row_pixel[r];
    EXPECT_GE(coverage[p], 0.5f);
    worst = std::max(worst, std::abs(double(filtered.pixels()[p].x) - b[r]));
    double sum = 0;
    for (uint32_t e = A.row_start[r]; e < A.row_start[r + 1]; ++e) sum += A.weight[e];
    worst_sum = std::max(worst_sum, std::abs(sum - 1.0));
  }
  RecordProperty("max_abs_error", fmt::format("{:.3g}", worst));
  EXPECT_LE(worst, 1e-4);
  EXPECT_LT(worst_sum, 1e-6);
}

TEST(Segmentation, DividesByCoverageAboveTheThreshold) {
  Image layer(2, 1), coverage(2, 1);
  layer.at(0, 0) = {0.2f, 0.4f, 0.6f, 1};
  coverage.at(0, 0) = glm::vec4(0.8f);
  layer.at(1, 0) = {0.1f, 0.1f, 0.1f, 1};
  coverage.at(1, 0) = glm::vec4(0.3f);
  const Image s = segment_layer(layer, coverage, 0.5f);
  EXPECT_NEAR(s.at(0, 0).x, 0.25f, 1e-7);
  EXPECT_NEAR(s.at(0, 0).z, 0.75f, 1e-7);
  EXPECT_EQ(s.at(0, 0).w, 1.0f);
  EXPECT_EQ(s.at(1, 0).w, 0.0f) << "below the threshold: not a constraint";
}

INSTANTIATE_TEST_SUITE_P(
    Filters, CaptureConformance,
    testing::Values(Case{gpu::FilterMode::Bilinear, false, 64}, Case{gpu::FilterMode::Bilinear, true, 512},
                    Case{gpu::FilterMode::Trilinear, false, 64}, Case{gpu::FilterMode::Trilinear, true, 64},
                    Case{gpu::FilterMode::Trilinear, false, 512}, Case{gpu::FilterMode::Trilinear, true, 512},
                    Case{gpu::FilterMode::Anisotropic, false, 64}, Case{gpu::FilterMode::Anisotropic, true, 64},
                    Case{gpu::FilterMode::Anisotropic, false, 512}, Case{gpu::FilterMode::Anisotropic, true, 512}),
    case_name);

INSTANTIATE_TEST_SUITE_P(Filters, ClusteredProbes,
                         testing::Values(Case{gpu::FilterMode::Bilinear, false, 64},
                                         Case{gpu::FilterMode::Bilinear, true, 512},
                                         Case{gpu::FilterMode::Trilinear, false, 64},
                                         Case{gpu::FilterMode::Trilinear, true, 512}),
                         case_name);

}  // namespace
}  // namespace rayfold
