// Texture inference driven directly, without the compiler (docs/design.md, "Least squares" and
// "Baselines"): a glossy floor seen from two viewpoints of one diffuse group, a matte ball
// shadowing and occluding part of it. The least-squares textures must reproduce the segmented
// gold layers better than both baselines, forward mapping and the ray-traced texture, measured
// through the same rows.

#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "engine/gpu/object_raster.h"
#include "engine/image/metrics.h"
#include "engine/infer/chart.h"
#include "engine/infer/texture_inference.h"
#include "engine/trace/gold_renderer.h"
#include "engine/trace/texture_tracer.h"
#include "tests/support/test_scenes.h"
#include "tests/support/vulkan_fixture.h"

namespace rayfold {
namespace {

constexpr uint32_t kWidth = 48, kHeight = 36;

Scene floor_with_ball() {
  Scene scene;
  Material glossy;
  glossy.base_color = {0.7f, 0.6f, 0.5f, 1.0f};
  glossy.metallic = 0.0f;
  glossy.roughness = 0.35f;
  test::add_object(scene, "floor", test::make_quad(1.5f, 1.5f), glossy,
                   glm::rotate(glm::mat4(1.0f), glm::radians(-90.0f), glm::vec3(1, 0, 0)));
  test::add_object(scene, "ball", test::make_flat_sphere(0.3f, 16, 8), test::lambert({0.2f, 0.4f, 0.8f}),
                   glm::translate(glm::mat4(1.0f), glm::vec3(0.2f, 0.3f, 0.1f)));
  // 12 W/sr from 2.2 m up, off to one side so the ball's shadow falls on the floor.
  test::add_point_light(scene, {0.8f, 2.2f, 0.8f}, glm::vec3(12.0f));
  // The group's two viewpoints: 3 m out and 2 m up, 12° either side of the floor's axis.
  for (float deg : {-12.0f, 12.0f}) {
    const float a = glm::radians(deg);
    test::add_camera(scene, {3.0f * std::sin(a), 2.0f, 3.0f * std::cos(a)}, glm::vec3(0.0f), 0.7f);
  }
  return scene;
}

class TextureInferenceTest : public test::VulkanTest {};

TEST_F(TextureInferenceTest, LeastSquaresBeatsBothBaselinesOnEveryLayer) {
  const Scene scene = floor_with_ball();
  ChartBuilder builder(context(), scene, kWidth, kHeight);
  for (const Camera& camera : scene.cameras) builder.add_sample(scene, camera);
  ChartSettings chart_settings;
  chart_settings.max_texture_size = 2048;
  const Chart chart = builder.chart(0, chart_settings);
  ASSERT_GT(chart.visible_triangles, 0u);
  Scene cut = scene;
  cut.objects[0].mesh = gpu::with_branch_cut(scene.objects[0].mesh, chart.mapping);

  const InferenceSettings settings{.filter = gpu::FilterMode::Trilinear,
                                   .supersampling = 2,
                                   .coverage_threshold = 0.5f,
                                   .tolerance = 1e-3f,
                                   .forward_mapping = true};
  TextureInference inference(context(), cut, {chart, std::nullopt}, kWidth, kHeight, settings);
  GoldRenderSettings gold_settings;
  gold_settings.width = int(kWidth);
  gold_settings.height = int(kHeight);
  gold_settings.samples_per_pixel = 64;
  for (size_t s = 0; s < cut.cameras.size(); ++s) {
    const Camera& camera = cut.cameras[s];
    gold_settings.seed = s;
    const GoldLayers gold = render_gold(cut, camera, gold_settings);
    const ObjectLayers* floor = gold.find("floor");
    ASSERT_NE(floor, nullptr);
    ASSERT_TRUE(inference.observe(0, cut, camera, {floor->coverage, floor->diffuse, floor->specular}, s));

    TextureTraceRequest trace;
    trace.width = chart.width;
    trace.height = chart.height;
    for (const glm::vec2& uv : cut.objects[0].mesh.uvs)
      trace.texture_coordinates.push_back(chart.mapping.uv_to_texture * glm::vec3(uv, 1.0f));
    trace.eye = glm::vec3(glm::inverse(cut.view_matrix(camera))[3]);
    trace.samples_per_texel = 16;
    trace.seed = s;
    const TracedTexture traced = trace_into_texture(cut, trace, GoldRenderSettings());
    inference.measure_traced(0, traced.diffuse, traced.specular);
  }
  const GroupTextures group = inference.solve_group();
  ASSERT_EQ(group.objects.size(), 1u);
  const ObjectTextures& floor = group.objects[0];
  EXPECT_EQ(floor.samples, (std::vector<size_t>{0, 1}));
  EXPECT_EQ(floor.diffuse.size(), floor.layout.texel_count());
  ASSERT_EQ(floor.specular.size(), 2u);
  // The diffuse layer is solved once for the group, the specular layer once per sample.
  EXPECT_EQ(floor.fit[size_t(InferredLayer::Diffuse)].solves, 1);
  EXPECT_EQ(floor.fit[size_t(InferredLayer::Specular)].solves, 2);

  // Measured (lavapipe; 48×36 at 2× supersampling, 64 gold paths per pixel, 16 per
  // texel), PSNR with peak 1 (the layers are dim, the specular one very much so):
  //   diffuse:  least squares 56.98 dB, forward mapping 41.83 dB, ray-traced texture 48.98 dB;
  //   specular: least squares 87.00 dB, forward mapping 66.00 dB, ray-traced texture 64.35 dB.
  // The margins asserted are about half the measured gains.
  const char* const names[] = {"diffuse", "specular"};
  const double over_forward[] = {7.0, 10.0}, over_traced[] = {4.0, 10.0};
  for (size_t l = 0; l < kInferredLayers; ++l) {
    const LayerFit& fit = floor.fit[l];
    const auto& e = fit.squared_error;
    const double least_squares = psnr_db(e[size_t(InferenceMethod::LeastSquares)] / fit.values);
    const double forward = psnr_db(e[size_t(InferenceMethod::ForwardMapping)] / fit.values);
    const double traced = psnr_db(e[size_t(InferenceMethod::RaytracedTexture)] / fit.traced_values);
    RecordProperty(std::string(names[l]) + "_psnr_db",
                   std::to_string(least_squares) + " " + std::to_string(forward) + " " + std::to_string(traced));
    SCOPED_TRACE(names[l]);
    EXPECT_EQ(fit.samples, 2);
    EXPECT_EQ(fit.traced_values, fit.values);
    EXPECT_TRUE(std::isfinite(least_squares));
    EXPECT_GT(least_squares, forward + over_forward[l]) << least_squares << " dB vs. " << forward << " dB";
    EXPECT_GT(least_squares, traced + over_traced[l]) << least_squares << " dB vs. " << traced << " dB";
  }
}

}  // namespace
}  // namespace rayfold
