// render_gold against analytic answers: furnaces, dielectric reflectance and Beer's law,
// a spherical light against the point light of the same intensity; the layer identities; and
// determinism across runs and thread counts. Every estimate is compared with its expected value
// within a stated number of standard errors, computed from the spread of independent pixels.

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <numbers>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "engine/core/error.h"
#include "engine/trace/bsdf.h"
#include "engine/trace/gold_renderer.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_scenes.h"

namespace rayfold {
namespace {

using test::add_camera;
using test::add_object;

// Mean and standard error of the mean over the pixels `use` selects, of value(x, y). Pixels are
// independent estimates (each has its own random stream), so SE = stddev / √n.
struct PixelEstimate {
  double mean = 0.0;
  double standard_error = 0.0;
  size_t pixels = 0;
};

PixelEstimate estimate(const GoldLayers& layers, const std::function<bool(int, int)>& use,
                       const std::function<double(int, int)>& value) {
  double sum = 0.0, sum_sq = 0.0;
  size_t n = 0;
  for (int y = 0; y < layers.height; ++y)
    for (int x = 0; x < layers.width; ++x) {
      if (!use(x, y)) continue;
      const double v = value(x, y);
      sum += v;
      sum_sq += v * v;
      ++n;
    }
  PixelEstimate e;
  e.pixels = n;
  if (n < 2) return e;
  e.mean = sum / static_cast<double>(n);
  const double variance = (sum_sq - sum * e.mean) / static_cast<double>(n - 1);
  e.standard_error = std::sqrt(std::max(0.0, variance) / static_cast<double>(n));
  return e;
}

double grey(glm::vec4 v) { return (double(v.r) + double(v.g) + double(v.b)) / 3.0; }

std::function<bool(int, int)> fully_covered(const GoldLayers& layers, int object) {
  return [&layers, object](int x, int y) {
    return layers.objects[static_cast<size_t>(object)].coverage.at(x, y).r == 1.0f;
  };
}

std::function<double(int, int)> combined(const GoldLayers& layers) {
  return [&layers](int x, int y) { return grey(layers.combined.at(x, y)); };
}

GoldRenderSettings small_settings(int width, int height, int spp) {
  GoldRenderSettings s;
  s.width = width;
  s.height = height;
  s.samples_per_pixel = spp;
  s.threads = 2;
  s.seed = 1;
  return s;
}

// A Lambertian ball (albedo a = 0.5) inside a closed sphere that only emits (radiance Le = 1,
// albedo 0). The ball is convex, so every direction above any of its points reaches the
// enclosure: irradiance E = π·Le and L = (a/π)·E = a·Le = 0.5, with no further bounces that
// matter (the enclosure reflects nothing).
TEST(GoldFurnace, BallInEmittingEnclosureReflectsAlbedoTimesRadiance) {
  Scene scene;
  const int ball = add_object(scene, "ball", test::make_flat_sphere(1.0f, 48, 24), test::lambert(glm::vec3(0.5f)));
  add_object(scene, "enclosure", test::make_flat_sphere(6.0f, 32, 16), test::emitter(glm::vec3(1.0f)));
  add_camera(scene, {0.0f, 0.0f, 3.5f}, glm::vec3(0.0f), 0.7f);
  const GoldLayers layers = render_gold(scene, scene.cameras[0], small_settings(64, 64, 16));

  const PixelEstimate e = estimate(layers, fully_covered(layers, ball), combined(layers));
  RecordProperty("furnace_mean", fmt::format("{:.5f}", e.mean));
  RecordProperty("furnace_standard_error", fmt::format("{:.5f}", e.standard_error));
  ASSERT_GT(e.pixels, 1000u);
  EXPECT_LT(e.standard_error, 0.002);
  EXPECT_NEAR(e.mean, 0.5, 3.0 * e.standard_error) << "SE " << e.standard_error << " over " << e.pixels << " pixels";
  // The enclosure seen directly is its emission alone.
  const PixelEstimate wall = estimate(layers, fully_covered(layers, 1), combined(layers));
  EXPECT_NEAR(wall.mean, 1.0, 1e-5);
}

// Every surface with albedo a = 0.5 and emission Le = 1 in a closed scene: radiance is uniform
// and obeys L_k = Le + a·L_(k−1). Emission at the first hit plus light sampling at path vertices
// 0..B (B = max_bounces) sums the series to order B+1: L = Le·(1 − a^(B+2))/(1 − a), which for
// B = 6 is 1.9921875 everywhere (Russian roulette keeps it unbiased).
TEST(GoldFurnace, UniformFurnaceSumsTheBounceSeries) {
  Scene scene;
  add_object(scene, "ball", test::make_flat_sphere(1.0f, 32, 16), test::emitter(glm::vec3(1.0f), glm::vec3(0.5f)));
  add_object(scene, "enclosure", test::make_flat_sphere(4.0f, 32, 16), test::emitter(glm::vec3(1.0f), glm::vec3(0.5f)));
  add_camera(scene, {0.0f, 0.5f, 3.0f}, glm::vec3(0.0f), 1.2f);
  GoldRenderSettings settings = small_settings(48, 48, 16);
  settings.max_bounces = 6;
  settings.roulette_after = 2;
  const GoldLayers layers = render_gold(scene, scene.cameras[0], settings);

  const double expected = (1.0 - std::pow(0.5, settings.max_bounces + 2)) / (1.0 - 0.5);
  const PixelEstimate e = estimate(
      layers, [](int, int) { return true; }, combined(layers));
  RecordProperty("uniform_furnace_mean", fmt::format("{:.5f}", e.mean));
  RecordProperty("uniform_furnace_standard_error", fmt::format("{:.5f}", e.standard_error));
  EXPECT_LT(e.standard_error, 0.01);
  EXPECT_NEAR(e.mean, expected, 3.0 * e.standard_error) << "SE " << e.standard_error;
}

// The camera looks straight at the flat front face of a strongly absorbing glass block
// (ior 1.5; nothing that enters comes back); behind the camera a black emitter of radiance 1
// fills every reflected direction. The pixel value is the interface's reflectance, which at
// normal incidence is ((1.5−1)/(1.5+1))² = 0.04 (the view spans < 0.6°, where R changes by < 1e-6).
TEST(GoldDielectric, NormalIncidenceReflectanceIsFourPercent) {
  Scene scene;
  Material absorbing = test::glass(1.5f);
  absorbing.attenuation_color = glm::vec3(0.001f);
  absorbing.attenuation_distance = 0.01f;  // σ = 690/m: e^(−690) through the 1 m block
  const int block = add_object(scene, "block", test::make_box({-5, -5, -1}, {5, 5, 0}), absorbing);
  add_object(scene, "lamp", test::make_quad(20.0f, 20.0f), test::emitter(glm::vec3(1.0f)),
             glm::translate(glm::mat4(1.0f), {0, 0, 4}) *
                 glm::rotate(glm::mat4(1.0f), std::numbers::pi_v<float>, {0, 1, 0}));
  add_camera(scene, {0.0f, 0.0f, 2.0f}, glm::vec3(0.0f), 0.02f);
  const GoldLayers layers = render_gold(scene, scene.cameras[0], small_settings(128, 128, 16));

  const PixelEstimate e = estimate(layers, fully_covered(layers, block), combined(layers));
  RecordProperty("reflectance_mean", fmt::format("{:.5f}", e.mean));
  RecordProperty("reflectance_standard_error", fmt::format("{:.5f}", e.standard_error));
  ASSERT_EQ(e.pixels, 128u * 128u);
  EXPECT_NEAR(e.mean, 0.04, 0.002);
  EXPECT_NEAR(e.mean, 0.04, 3.0 * e.standard_error);
  // Reflection is specular, never diffuse.
  EXPECT_EQ(layers.objects[static_cast<size_t>(block)].diffuse.at(64, 64), glm::vec4(0, 0, 0, 1));
}

// A glass slab (ior 1.5, thickness d = 0.5) with attenuation colour 0.5 at distance 0.5 in
// front of an emitter of radiance 1, nothing behind the camera. Internal transmittance
// τ = exp(−σd) = 0.5^(d/0.5) = 0.5; with R = 0.04 per face and every internal reflection summed,
// T = (1−R)²τ / (1 − R²τ²) = 0.460984.
TEST(GoldDielectric, SlabTransmitsPerBeersLaw) {
  Scene scene;
  Material tinted = test::glass(1.5f);
  tinted.attenuation_color = glm::vec3(0.5f);
  tinted.attenuation_distance = 0.5f;
  const int slab = add_object(scene, "slab", test::make_box({-5, -5, -0.5f}, {5, 5, 0}), tinted);
  add_object(scene, "lamp", test::make_quad(20.0f, 20.0f), test::emitter(glm::vec3(1.0f)),
             glm::translate(glm::mat4(1.0f), {0, 0, -3}));
  add_camera(scene, {0.0f, 0.0f, 2.0f}, glm::vec3(0.0f), 0.02f);
  const GoldLayers layers = render_gold(scene, scene.cameras[0], small_settings(128, 128, 16));

  const double r = 0.04, tau = 0.5;
  const double expected = (1 - r) * (1 - r) * tau / (1 - r * r * tau * tau);
  const PixelEstimate e = estimate(layers, fully_covered(layers, slab), combined(layers));
  RecordProperty("beer_mean", fmt::format("{:.5f}", e.mean));
  RecordProperty("beer_standard_error", fmt::format("{:.5f}", e.standard_error));
  ASSERT_EQ(e.pixels, 128u * 128u);
  EXPECT_NEAR(e.mean, expected, 3.0 * e.standard_error) << "expected " << expected;
  EXPECT_NEAR(e.mean / expected, 1.0, 0.01);
}

// A sphere of uniform radiance lights every point that sees all of it exactly like a point
// light of the same intensity at its centre (E = I cos θ / d²). The plane's pixels under the
// spherical light (light sampling + BSDF hits, MIS) match those under the point light, whose
// samples land on the same film positions.
TEST(GoldLights, SphericalLightMatchesPointLightOfSameIntensity) {
  auto render = [](float radius) {
    Scene scene;
    add_object(scene, "plane", test::make_quad(2.0f, 2.0f), test::lambert(glm::vec3(0.8f)));
    test::add_point_light(scene, {1.2f, 0.3f, 1.0f}, glm::vec3(3.0f), radius);
    add_camera(scene, {0.0f, 0.0f, 3.0f}, glm::vec3(0.0f), 0.8f);
    GoldRenderSettings settings = small_settings(48, 48, 16);
    settings.max_bounces = 1;  // the BSDF sample that may hit the sphere, and nothing more
    return render_gold(scene, scene.cameras[0], settings);
  };
  const GoldLayers point = render(0.0f), sphere = render(0.2f);
  const PixelEstimate difference = estimate(sphere, fully_covered(sphere, 0), [&](int x, int y) {
    return grey(sphere.combined.at(x, y)) - grey(point.combined.at(x, y));
  });
  const PixelEstimate level = estimate(point, fully_covered(point, 0), combined(point));
  ASSERT_GT(difference.pixels, 2000u);
  EXPECT_GT(level.mean, 0.05);
  EXPECT_NEAR(difference.mean, 0.0, 3.0 * difference.standard_error + 1e-6) << "point light level " << level.mean;
  EXPECT_LT(std::abs(difference.mean) / level.mean, 0.01);
}

void expect_identical(const Image& a, const Image& b, const std::string& what) {
  ASSERT_EQ(a.pixel_count(), b.pixel_count()) << what;
  EXPECT_EQ(std::memcmp(a.floats().data(), b.floats().data(), a.floats().size_bytes()), 0) << what << " differs";
}

void expect_identical(const GoldLayers& a, const GoldLayers& b) {
  expect_identical(a.combined, b.combined, "combined");
  expect_identical(a.background, b.background, "background");
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (size_t o = 0; o < a.objects.size(); ++o) {
    expect_identical(a.objects[o].coverage, b.objects[o].coverage, a.objects[o].name + " coverage");
    expect_identical(a.objects[o].diffuse, b.objects[o].diffuse, a.objects[o].name + " diffuse");
    expect_identical(a.objects[o].specular, b.objects[o].specular, a.objects[o].name + " specular");
  }
  EXPECT_EQ(a.attributes, b.attributes);
}

// Irradiance at `point` (surface normal n) from a uniform emitter polygon of radiance Le that it
// sees whole: Lambert's formula, E = Le/2 · Σ_i θ_i · n·(v_i × v_(i+1))/|v_i × v_(i+1)|, with v_i
// the directions to the vertices in order and θ_i the angle between consecutive ones.
double polygon_irradiance(glm::dvec3 point, glm::dvec3 n, const std::vector<glm::dvec3>& polygon, double radiance) {
  double sum = 0.0;
  for (size_t i = 0; i < polygon.size(); ++i) {
    const glm::dvec3 a = glm::normalize(polygon[i] - point),
                     b = glm::normalize(polygon[(i + 1) % polygon.size()] - point);
    const glm::dvec3 c = glm::cross(a, b);
    sum += std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0)) * glm::dot(n, c) / glm::length(c);
  }
  return 0.5 * radiance * std::abs(sum);
}

// A Lambertian floor (albedo 0.5) under a small emissive square (0.2 m wide, radiance 50, 1 m up),
// seen from straight above through a narrow view (the irradiance varies by < 0.2% across it).
// One bounce: the floor's light sample at the first hit, and its BSDF sample, which may hit the lamp.
Scene small_lamp_scene() {
  Scene scene;
  add_object(scene, "floor", test::make_quad(3.0f, 3.0f), test::lambert(glm::vec3(0.5f)));
  add_object(scene, "lamp", test::make_quad(0.1f, 0.1f), test::emitter(glm::vec3(50.0f)),
             glm::translate(glm::mat4(1.0f), {0.0f, 0.0f, 1.0f}));
  add_camera(scene, {0.0f, -0.3f, 0.6f}, glm::vec3(0.0f, 0.0f, 0.0f), 0.03f);
  return scene;
}

double small_lamp_expected() {
  // The camera sees the floor near the origin; the irradiance there, times albedo/π.
  const std::vector<glm::dvec3> lamp = {{-0.1, -0.1, 1.0}, {0.1, -0.1, 1.0}, {0.1, 0.1, 1.0}, {-0.1, 0.1, 1.0}};
  return 0.5 / std::numbers::pi * polygon_irradiance({0, 0, 0}, {0, 0, 1}, lamp, 50.0);
}

// Next-event estimation on the emissive triangles with MIS against BSDF sampling, and BSDF
// sampling alone, both converge to the analytic value; light sampling gets there with far
// fewer samples: its standard error at equal samples is at least 30× smaller (measured: ~1000×),
// so BSDF sampling alone needs 900× the samples (and more) for the same error.
TEST(GoldLights, SmallEmitterConvergesWithFewerSamplesThanBsdfSamplingAlone) {
  const Scene scene = small_lamp_scene();
  GoldRenderSettings settings = small_settings(48, 48, 16);
  settings.max_bounces = 1;
  settings.clamp_indirect = 0.0f;
  const GoldLayers nee = render_gold(scene, scene.cameras[0], settings);
  settings.sample_emissive_meshes = false;
  const GoldLayers bsdf = render_gold(scene, scene.cameras[0], settings);
  const double expected = small_lamp_expected();
  const PixelEstimate a = estimate(nee, fully_covered(nee, 0), combined(nee));
  const PixelEstimate b = estimate(bsdf, fully_covered(bsdf, 0), combined(bsdf));
  RecordProperty("small_emitter", fmt::format("expected {:.5f}; NEE+MIS {:.5f} ± {:.5f}; BSDF alone {:.5f} ± {:.5f}",
                                              expected, a.mean, a.standard_error, b.mean, b.standard_error));
  ASSERT_EQ(a.pixels, 48u * 48u);
  EXPECT_NEAR(a.mean, expected, 3.0 * a.standard_error + 1e-3 * expected);
  EXPECT_NEAR(b.mean, expected, 3.0 * b.standard_error + 1e-3 * expected);
  EXPECT_LT(a.standard_error * 30.0, b.standard_error);
}

// The emitting enclosure of the first furnace, found by BSDF sampling alone, gives the same 0.5.
TEST(GoldFurnace, BsdfSamplingAloneFindsTheSameFurnace) {
  Scene scene;
  const int ball = add_object(scene, "ball", test::make_flat_sphere(1.0f, 48, 24), test::lambert(glm::vec3(0.5f)));
  add_object(scene, "enclosure", test::make_flat_sphere(6.0f, 32, 16), test::emitter(glm::vec3(1.0f)));
  add_camera(scene, {0.0f, 0.0f, 3.5f}, glm::vec3(0.0f), 0.7f);
  GoldRenderSettings settings = small_settings(64, 64, 16);
  settings.sample_emissive_meshes = false;
  const GoldLayers layers = render_gold(scene, scene.cameras[0], settings);
  const PixelEstimate e = estimate(layers, fully_covered(layers, ball), combined(layers));
  // Cosine sampling in a uniform enclosure has no variance at all: the margin is float rounding.
  EXPECT_NEAR(e.mean, 0.5, 3.0 * e.standard_error + 1e-6) << "SE " << e.standard_error;
}

// Firefly control: in the small-lamp scene a floor sample's one contribution is its light sample
// (with no bounce there is nothing else), a channel sum of about 0.94; clamped at 0.5 (direct)
// every pixel's channel sum stays at or below 0.5. The layers still sum to combined, and the clamp only lowers light.
TEST(GoldClamp, DirectClampBoundsEverySampleAndKeepsTheLayerIdentity) {
  const Scene scene = small_lamp_scene();
  GoldRenderSettings settings = small_settings(32, 32, 16);
  settings.max_bounces = 0;
  settings.clamp_indirect = 0.0f;
  const GoldLayers free = render_gold(scene, scene.cameras[0], settings);
  settings.clamp_direct = 0.5f;
  const GoldLayers clamped = render_gold(scene, scene.cameras[0], settings);
  float brightest_free = 0.0f, brightest = 0.0f;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      const glm::vec4 f = free.combined.at(x, y), c = clamped.combined.at(x, y);
      brightest_free = std::max(brightest_free, f.r + f.g + f.b);
      brightest = std::max(brightest, c.r + c.g + c.b);
      const glm::vec4 sum = clamped.background.at(x, y) + clamped.objects[0].diffuse.at(x, y) +
                            clamped.objects[0].specular.at(x, y) + clamped.objects[1].diffuse.at(x, y) +
                            clamped.objects[1].specular.at(x, y);
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(c[k], sum[k], 1e-6f * std::abs(sum[k]));
      ASSERT_LE(c.r, f.r + 1e-6f);
    }
  RecordProperty("channel_sum", fmt::format("brightest {:.3f} clamped at 0.5, {:.3f} free", brightest, brightest_free));
  EXPECT_GT(brightest_free, 0.75f) << "no sample exceeded the clamp: the test tests nothing";
  EXPECT_LE(brightest, 0.5f + 1e-5f);
}

// Indirect clamping: a sphere in an enclosure lit only by a tiny, very bright emitter, seen via
// the enclosure's diffuse walls. Clamped at 10 (Cycles' default) the pixel values stay within
// what paths of at most max_bounces vertices can add below the clamp, the layers sum to combined,
// and the mean drops (the bias clamping buys its variance with).
TEST(GoldClamp, IndirectClampBoundsTheFurnaceWithATinyBrightEmitter) {
  Scene scene;
  add_object(scene, "ball", test::make_flat_sphere(0.5f, 32, 16), test::lambert(glm::vec3(0.8f)));
  add_object(scene, "room", test::make_flat_sphere(4.0f, 32, 16), test::lambert(glm::vec3(0.8f)));
  add_object(scene, "spark", test::make_quad(0.01f, 0.01f), test::emitter(glm::vec3(2e5f)),
             glm::translate(glm::mat4(1.0f), {0.0f, 3.9f, 0.0f}) *
                 glm::rotate(glm::mat4(1.0f), 0.5f * std::numbers::pi_v<float>, {1, 0, 0}));
  add_camera(scene, {0.0f, -1.5f, 2.5f}, glm::vec3(0.0f), 0.9f);
  GoldRenderSettings settings = small_settings(32, 32, 16);
  settings.max_bounces = 3;
  settings.clamp_indirect = 0.0f;
  GoldRenderStats stats;
  const GoldLayers free = render_gold(scene, scene.cameras[0], settings);
  settings.clamp_indirect = 10.0f;
  const GoldLayers clamped = render_gold(scene, scene.cameras[0], settings, &stats);
  double mean_free = 0.0, mean = 0.0;
  float brightest = 0.0f;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      const glm::vec4 c = clamped.combined.at(x, y), f = free.combined.at(x, y);
      glm::vec4 sum = clamped.background.at(x, y);
      for (const ObjectLayers& o : clamped.objects) sum += o.diffuse.at(x, y) + o.specular.at(x, y);
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(c[k], sum[k], 1e-6f * std::abs(sum[k]) + 1e-30f);
      if (clamped.objects[2].coverage.at(x, y).r > 0.0f) continue;  // the spark itself, seen directly
      mean += grey(c), mean_free += grey(f);
      brightest = std::max(brightest, c.r + c.g + c.b);
    }
  // A ball or wall sample: its direct light (unclamped, but the spark lights the ball's upper
  // half and the walls directly only through its tiny solid angle) plus at most 3 indirect
  // contributions of at most 10 each. Direct light at those points is below 3e5·1e-4·0.8/π·… ≈ 0.6.
  RecordProperty("indirect_clamp", fmt::format("mean {:.4f} clamped, {:.4f} free; brightest sum {:.3f}", mean / 1024,
                                               mean_free / 1024, brightest));
  EXPECT_LE(brightest, 3 * 10.0f + 1.0f);
  EXPECT_LT(mean, mean_free);
}

// Adaptive sampling: an emitter seen directly has no noise at all, so every pixel stops at
// min_samples; a lit diffuse floor under a small lamp takes more, up to the maximum, and ends
// with less noise than min_samples alone give. Same bits on every run and thread count.
TEST(GoldAdaptive, FlatRegionStopsAtMinSamplesAndResultsAreBitIdentical) {
  Scene flat;
  add_object(flat, "wall", test::make_quad(5.0f, 5.0f), test::emitter(glm::vec3(0.7f)));
  add_camera(flat, {0.0f, 0.0f, 2.0f}, glm::vec3(0.0f), 0.5f);
  GoldRenderSettings settings = small_settings(24, 16, 256);
  settings.noise_threshold = 0.01f;
  settings.min_samples = 8;
  GoldRenderStats stats;
  render_gold(flat, flat.cameras[0], settings, &stats);
  EXPECT_EQ(stats.camera_samples, 24u * 16u * 8u);
  EXPECT_EQ(stats.noise_p99, 0.0);

  const Scene lamp = small_lamp_scene();
  GoldRenderSettings lit = small_settings(32, 32, 1024);
  lit.max_bounces = 1;
  lit.noise_threshold = 0.0004f;  // Cycles units: the raw estimate below 0.002
  lit.min_samples = 16;
  GoldRenderStats adaptive, fixed;
  const GoldLayers first = render_gold(lamp, lamp.cameras[0], lit, &adaptive);
  lit.threads = 1;
  const GoldLayers again = render_gold(lamp, lamp.cameras[0], lit);
  expect_identical(first, again);
  GoldRenderSettings minimum = lit;
  minimum.noise_threshold = 0.0f;
  minimum.samples_per_pixel = 16;
  render_gold(lamp, lamp.cameras[0], minimum, &fixed);
  const double per_pixel = double(adaptive.camera_samples) / (32 * 32);
  RecordProperty("adaptive",
                 fmt::format("{:.1f} samples a pixel; noise mean {:.4f} p99 {:.4f} (16 spp: {:.4f}, {:.4f})", per_pixel,
                             adaptive.noise_mean, adaptive.noise_p99, fixed.noise_mean, fixed.noise_p99));
  EXPECT_GT(per_pixel, 16.0);
  EXPECT_LT(per_pixel, 1024.0);
  EXPECT_LT(adaptive.noise_mean, fixed.noise_mean);
}

// Shadows through glass: a floor under a point light, with a thin clear glass pane (ior 1.5, no
// absorption) between them. With shadow rays crossing smooth glass, the floor under the pane gets
// the light's direct illumination times the pane's two Fresnel transmittances, (1 − 0.04)² at
// normal incidence; with glass opaque to them, nothing (a point light is found by no BSDF sample).
// A spherical light of the same intensity gives the same with bounces too: the BSDF paths
// refracted through the pane that reach it are not counted a second time.
TEST(GoldGlassShadows, ClearPaneTransmitsTheFresnelFactorAndCountsLightOnce) {
  auto render = [](float radius, bool through, int bounces) {
    Scene scene;
    add_object(scene, "floor", test::make_quad(3.0f, 3.0f), test::lambert(glm::vec3(0.5f)));
    add_object(scene, "pane", test::make_box({-1.0f, -1.0f, 0.50f}, {1.0f, 1.0f, 0.52f}), test::glass(1.5f));
    test::add_point_light(scene, {0.0f, 0.0f, 1.5f}, glm::vec3(2.0f), radius);
    add_camera(scene, {0.0f, -0.05f, 0.45f}, glm::vec3(0.0f), 0.05f);
    GoldRenderSettings settings = small_settings(32, 32, 16);
    settings.max_bounces = bounces;
    settings.clamp_indirect = 0.0f;
    settings.shadows_through_glass = through;
    return render_gold(scene, scene.cameras[0], settings);
  };
  // Direct light alone for the analytic value; with 3 bounces a BSDF path from the floor can be
  // refracted through both faces of the pane into the sphere (the floor–pane interreflection
  // adds the same light under either lamp).
  const GoldLayers point = render(0.0f, true, 0), opaque = render(0.0f, false, 0);
  const GoldLayers point3 = render(0.0f, true, 3), sphere3 = render(0.05f, true, 3);
  const PixelEstimate p = estimate(point, fully_covered(point, 0), combined(point));
  const PixelEstimate p3 = estimate(point3, fully_covered(point3, 0), combined(point3));
  const PixelEstimate s = estimate(sphere3, fully_covered(sphere3, 0), combined(sphere3));
  const PixelEstimate o = estimate(opaque, fully_covered(opaque, 0), combined(opaque));
  // E = I/d² at normal incidence (d = 1.5), L = albedo/π · E · T.
  const double t = 0.96 * 0.96, expected = 0.5 / std::numbers::pi * 2.0 / (1.5 * 1.5) * t;
  RecordProperty("glass_shadow",
                 fmt::format("expected {:.5f}; point {:.5f}; 3 bounces: point {:.5f} ± {:.5f}, sphere {:.5f} ± {:.5f}; "
                             "opaque {:.5f}",
                             expected, p.mean, p3.mean, p3.standard_error, s.mean, s.standard_error, o.mean));
  ASSERT_EQ(p.pixels, 32u * 32u);
  EXPECT_NEAR(p.mean / expected, 1.0, 0.005);
  EXPECT_NEAR(s.mean, p3.mean, 3.0 * std::hypot(s.standard_error, p3.standard_error) + 0.005 * p3.mean);
  EXPECT_LT(o.mean, 0.01 * expected);
}

// A scene with one object of each kind, lit by an emissive quad and a visible spherical light.
Scene layer_scene() {
  Scene scene;
  add_object(scene, "floor", test::make_quad(3.0f, 3.0f), test::lambert(glm::vec3(0.6f)),
             glm::rotate(glm::mat4(1.0f), -0.5f * std::numbers::pi_v<float>, {1, 0, 0}));
  add_object(scene, "mirror", test::make_box({-1.2f, 0.0f, -0.5f}, {-0.4f, 0.8f, 0.3f}), test::mirror(glm::vec3(0.9f)));
  add_object(scene, "glass", test::make_flat_sphere(0.4f, 24, 12), test::glass(1.5f),
             glm::translate(glm::mat4(1.0f), {0.6f, 0.4f, 0.0f}));
  Material plastic;
  plastic.base_color = glm::vec4(0.3f, 0.5f, 0.8f, 1.0f);
  plastic.metallic = 0.0f;
  plastic.roughness = 0.4f;
  add_object(scene, "plastic", test::make_box({0.1f, 0.0f, 0.6f}, {0.5f, 0.3f, 1.0f}), plastic);
  add_object(scene, "lamp", test::make_quad(0.6f, 0.6f), test::emitter(glm::vec3(4.0f)),
             glm::translate(glm::mat4(1.0f), {0.0f, 2.2f, 0.0f}) *
                 glm::rotate(glm::mat4(1.0f), 0.5f * std::numbers::pi_v<float>, {1, 0, 0}));
  test::add_point_light(scene, {-0.6f, 1.3f, 0.8f}, glm::vec3(2.0f), 0.08f);
  add_camera(scene, {0.0f, 1.2f, 3.2f}, {0.0f, 0.5f, 0.0f}, 0.9f);
  return scene;
}

TEST(GoldLayers, LayersSumToCombinedAndCoverageIsAPartition) {
  const Scene scene = layer_scene();
  GoldRenderStats stats;
  const GoldLayers layers = render_gold(scene, scene.cameras[0], small_settings(48, 36, 4), &stats);
  ASSERT_EQ(layers.objects.size(), scene.objects.size());
  EXPECT_EQ(stats.primary_rays, 48u * 36u * 4u);
  EXPECT_GT(stats.secondary_rays, 0u);
  EXPECT_GT(stats.shadow_rays, 0u);
  EXPECT_EQ(layers.attributes.at("renderer"), "rayfold-gold");
  EXPECT_EQ(layers.attributes.at("samples_per_pixel"), "4");

  glm::dvec3 totals_diffuse[5]{}, totals_specular[5]{};
  double background = 0.0;
  for (int y = 0; y < layers.height; ++y) {
    for (int x = 0; x < layers.width; ++x) {
      glm::dvec3 sum(layers.background.at(x, y));
      double coverage = 0.0;
      for (size_t o = 0; o < layers.objects.size(); ++o) {
        const ObjectLayers& l = layers.objects[o];
        const glm::vec4 c = l.coverage.at(x, y);
        ASSERT_TRUE(c.r >= 0.0f && c.r <= 1.0f) << l.name;
        ASSERT_TRUE(c.g == c.r && c.b == c.r && c.a == c.r) << "coverage in every channel";
        coverage += c.r;
        sum += glm::dvec3(l.diffuse.at(x, y)) + glm::dvec3(l.specular.at(x, y));
        totals_diffuse[o] += glm::dvec3(l.diffuse.at(x, y));
        totals_specular[o] += glm::dvec3(l.specular.at(x, y));
        if (c.r == 0.0f) {
          ASSERT_EQ(glm::vec3(l.diffuse.at(x, y)) + glm::vec3(l.specular.at(x, y)), glm::vec3(0.0f));
        }
      }
      ASSERT_LE(coverage, 1.0 + 1e-6);
      if (grey(layers.background.at(x, y)) > 0.0) {
        ASSERT_LT(coverage, 1.0) << "background shows only between objects";
      }
      const glm::vec4 c = layers.combined.at(x, y);
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(c[k], sum[k], 1e-6 * std::abs(sum[k]) + 1e-30) << x << "," << y;
      ASSERT_EQ(c.a, 1.0f);
      background += grey(layers.background.at(x, y));
    }
  }
  auto grey_sum = [](glm::dvec3 v) { return v.x + v.y + v.z; };
  EXPECT_GT(grey_sum(totals_diffuse[0]), 0.0) << "the floor is lit";
  EXPECT_EQ(grey_sum(totals_specular[0]), 0.0) << "a purely Lambertian floor has no specular layer";
  EXPECT_EQ(grey_sum(totals_diffuse[1]), 0.0) << "a mirror has no diffuse layer";
  EXPECT_GT(grey_sum(totals_specular[1]), 0.0);
  EXPECT_EQ(grey_sum(totals_diffuse[2]), 0.0) << "glass has no diffuse layer";
  EXPECT_GT(grey_sum(totals_specular[2]), 0.0);
  EXPECT_GT(grey_sum(totals_diffuse[3]), 0.0);
  EXPECT_GT(grey_sum(totals_specular[3]), 0.0) << "plastic has both";
  EXPECT_GT(background, 0.0) << "the spherical light seen directly is background";
}

TEST(GoldDeterminism, SameBitsOnEveryRunAndThreadCount) {
  const Scene scene = layer_scene();
  GoldRenderSettings settings = small_settings(40, 30, 4);
  settings.threads = 2;
  const GoldLayers first = render_gold(scene, scene.cameras[0], settings);
  const GoldLayers again = render_gold(scene, scene.cameras[0], settings);
  settings.threads = 1;
  uint64_t last_progress = 0;
  GoldRenderStats stats;
  const GoldLayers single =
      render_gold(scene, scene.cameras[0], settings, &stats, [&](uint64_t tiles) { last_progress = tiles; });
  expect_identical(first, again);
  expect_identical(first, single);
  EXPECT_EQ(stats.threads, 1u);
  EXPECT_EQ(last_progress, 3u * 2u) << "40×30 is 3×2 tiles of 16×16";

  settings.seed = 2;
  const GoldLayers other = render_gold(scene, scene.cameras[0], settings);
  EXPECT_NE(std::memcmp(first.combined.floats().data(), other.combined.floats().data(),
                        first.combined.floats().size_bytes()),
            0)
      << "another seed is another estimate";
}

TEST(GoldRenderer, RejectsBadSettings) {
  // Each bad setting is bad input (exit 65 at the command line) whose message names the setting
  // and the value, so that a user can tell which of them to fix.
  const Scene scene = layer_scene();
  GoldRenderSettings bounces = small_settings(8, 8, 1), roulette = small_settings(8, 8, 1);
  bounces.max_bounces = -1;
  roulette.roulette_after = -2;
  GoldRenderSettings clamp = small_settings(8, 8, 1), threshold = small_settings(8, 8, 1),
                     minimum = small_settings(8, 8, 4);
  clamp.clamp_indirect = -1.0f;
  threshold.noise_threshold = -0.5f;
  minimum.noise_threshold = 0.01f;
  minimum.min_samples = 5;
  const std::pair<GoldRenderSettings, std::string> cases[] = {
      {small_settings(0, 10, 1), "gold render size 0x10 must be positive"},
      {small_settings(8, -3, 1), "gold render size 8x-3 must be positive"},
      {small_settings(8, 8, 0), "samples per pixel must be at least 1, not 0"},
      {bounces, "max bounces must not be negative, not -1"},
      {roulette, "roulette_after must not be negative, not -2"},
      {clamp, "clamps must not be negative (0 turns one off), not 0 and -1"},
      {threshold, "the noise threshold must not be negative (0 turns adaptive sampling off), not -0.5"},
      {minimum, "min_samples must be between 1 and samples_per_pixel (4), not 5"}};
  for (const auto& [settings, message] : cases) {
    const Error e = test::expect_error([&] { (void)render_gold(scene, scene.cameras[0], settings); });
    EXPECT_EQ(e.kind(), ErrorKind::BadInput) << e.what();
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

TEST(GoldRenderer, MalformedMeshIsBadInputNamingTheObject) {
  Scene scene = layer_scene();
  scene.objects[2].mesh.indices.back() = 1000000;  // past the last vertex
  try {
    render_gold(scene, scene.cameras[0], small_settings(8, 8, 1));
    ADD_FAILURE() << "expected a bad-input error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput) << e.what();
    EXPECT_NE(std::string(e.what()).find("glass"), std::string::npos) << e.what();
  }
}

// Reflection layers (docs/layers.md, version 2). A perfect mirror quad at z = 0 facing +z, seen
// obliquely from the camera; behind the camera a large sky of radiance 1 facing the mirror, and a
// red Lambertian box, lit by a point light, that the mirror shows in a strip. Objects: 0 mirror,
// 1 sky, 2 box.
Scene reflection_scene() {
  Scene scene;
  add_object(scene, "mirror", test::make_quad(0.5f, 0.5f), test::mirror(glm::vec3(0.9f)));
  add_object(scene, "sky", test::make_quad(20.0f, 20.0f), test::emitter(glm::vec3(1.0f)),
             glm::translate(glm::mat4(1.0f), {0.0f, 0.0f, 6.0f}) *
                 glm::rotate(glm::mat4(1.0f), std::numbers::pi_v<float>, {0, 1, 0}));
  add_object(scene, "box", test::make_box({0.95f, -0.25f, 1.55f}, {1.45f, 0.25f, 2.05f}),
             test::lambert(glm::vec3(0.8f, 0.1f, 0.1f)));
  test::add_point_light(scene, {0.6f, 0.0f, 1.0f}, glm::vec3(1.0f));
  add_camera(scene, {-2.0f, 0.0f, 3.0f}, {0.0f, 0.0f, 0.0f}, 0.5f);
  return scene;
}

GoldRenderSettings reflection_settings(std::vector<int> near) {
  GoldRenderSettings s = small_settings(48, 36, 16);
  s.reflectors = {ReflectorSettings{.object = 0, .near = std::move(near)}};
  return s;
}

TEST(GoldReflections, MirrorSpecularIsFresnelTimesTheSkyItReflects) {
  const Scene scene = reflection_scene();
  const GoldLayers layers = render_gold(scene, scene.cameras[0], reflection_settings({}));
  ASSERT_EQ(layers.reflections.size(), 1u);
  const ReflectionLayers& r = layers.reflections[0];
  EXPECT_EQ(r.object, "mirror");
  const ObjectLayers& mirror = layers.objects[0];
  size_t sky_pixels = 0;
  for (int y = 0; y < layers.height; ++y)
    for (int x = 0; x < layers.width; ++x) {
      const float coverage = mirror.coverage.at(x, y).r;
      ASSERT_EQ(r.local.at(x, y), glm::vec4(0.0f)) << "a flat mirror does not see itself, and nothing is near";
      if (coverage == 0.0f) {
        ASSERT_EQ(glm::vec3(r.fresnel.at(x, y)) + glm::vec3(r.distant.at(x, y)), glm::vec3(0.0f));
        continue;
      }
      // Where every sample's reflection is the sky, the incident light is exactly its radiance
      // and the specular layer is Fresnel times it, bit for bit (a delta lobe, weight F).
      if (coverage == 1.0f && glm::vec3(r.distant.at(x, y)) == glm::vec3(1.0f)) {
        ++sky_pixels;
        ASSERT_EQ(glm::vec3(mirror.specular.at(x, y)), glm::vec3(r.fresnel.at(x, y))) << x << "," << y;
        const float cos_view = glm::dot(glm::normalize(glm::vec3(-2.0f, 0.0f, 3.0f)), glm::vec3(0, 0, 1));
        ASSERT_NEAR(r.fresnel.at(x, y).r, fresnel_schlick(glm::vec3(0.9f), glm::vec3(1.0f), cos_view).r, 2e-3)
            << "Schlick's reflectance of the metal at about the view's angle";
      }
    }
  EXPECT_GT(sky_pixels, 120u);
}

TEST(GoldReflections, NearObjectsAreLocalAndTheDistantLayerSeesThroughThem) {
  const Scene scene = reflection_scene();
  const GoldLayers far = render_gold(scene, scene.cameras[0], reflection_settings({}));
  const GoldLayers near = render_gold(scene, scene.cameras[0], reflection_settings({2}));
  const ReflectionLayers &as_distant = far.reflections[0], &as_local = near.reflections[0];
  const ObjectLayers& mirror = near.objects[0];
  size_t box_pixels = 0;
  std::vector<double> residual;
  glm::dvec3 local_light(0.0), distant_light(0.0);  // over those pixels, near and far
  for (int y = 0; y < near.height; ++y)
    for (int x = 0; x < near.width; ++x) {
      const glm::vec4 local = as_local.local.at(x, y);
      ASSERT_LE(local.a, mirror.coverage.at(x, y).r);
      if (mirror.coverage.at(x, y).r != 1.0f || local.a != 1.0f) continue;
      ++box_pixels;
      // Every reflected ray met the box first: its light is local, and the distant layer is
      // the sky behind it; listed as distant, the box's red is the distant layer's.
      ASSERT_EQ(glm::vec3(as_local.distant.at(x, y)), glm::vec3(1.0f)) << x << "," << y;
      local_light += glm::dvec3(local);
      distant_light += glm::dvec3(as_distant.distant.at(x, y));
      ASSERT_EQ(as_distant.local.at(x, y), glm::vec4(0.0f));
      // The path's own estimate and the layers' agree in expectation: specular = F·local here.
      residual.push_back(double(mirror.specular.at(x, y).r) - double(as_local.fresnel.at(x, y).r) * local.r);
    }
  ASSERT_GE(box_pixels, 20u);
  EXPECT_GT(local_light.r, 2.0 * local_light.g) << "the red box, as the local layer";
  EXPECT_GT(distant_light.r, 2.0 * distant_light.g) << "the red box, as the distant layer when not near";
  double mean = 0.0, square = 0.0;
  for (double d : residual) mean += d / double(residual.size());
  for (double d : residual) square += (d - mean) * (d - mean) / double(residual.size() - 1);
  const double standard_error = std::sqrt(square / double(residual.size()));
  EXPECT_NEAR(mean, 0.0, 4.0 * standard_error + 1e-6) << "over " << residual.size() << " pixels";
}

TEST(GoldReflections, OtherLayersAreTheSameBitsWithOrWithoutReflectors) {
  const Scene scene = layer_scene();
  GoldRenderSettings settings = small_settings(40, 30, 4);
  const GoldLayers plain = render_gold(scene, scene.cameras[0], settings);
  // The mirror box and the glossy plastic box, listed out of order: the layers come in object order.
  settings.reflectors = {ReflectorSettings{.object = 3, .near = {0}}, ReflectorSettings{.object = 1, .near = {}}};
  const GoldLayers reflecting = render_gold(scene, scene.cameras[0], settings);
  expect_identical(plain, reflecting);
  ASSERT_EQ(reflecting.reflections.size(), 2u);
  EXPECT_EQ(reflecting.reflections[0].object, "mirror");
  EXPECT_EQ(reflecting.reflections[1].object, "plastic");
  double plastic_local = 0.0;
  for (const glm::vec4& p : reflecting.reflections[1].local.pixels()) plastic_local += p.a;
  EXPECT_GT(plastic_local, 0.0) << "the plastic box reflects the floor it stands on, listed as near";

  settings.reflectors = {ReflectorSettings{.object = 1, .near = {}}, ReflectorSettings{.object = 1, .near = {}}};
  EXPECT_THROW((void)render_gold(scene, scene.cameras[0], settings), Error);
  settings.reflectors = {ReflectorSettings{.object = 9, .near = {}}};
  EXPECT_THROW((void)render_gold(scene, scene.cameras[0], settings), Error);
}

}  // namespace
}  // namespace rayfold
