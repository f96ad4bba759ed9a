// render_gold against analytic answers: furnaces, dielectric reflectance and Beer's law,
// a spherical light against the point light of the same intensity; the layer identities; and
// determinism across runs and thread counts. Every estimate is compared with its expected value
// within a stated number of standard errors, computed from the spread of independent pixels.

#include <cmath>
#include <cstring>
#include <functional>
#include <numbers>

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
  const std::pair<GoldRenderSettings, std::string> cases[] = {
      {small_settings(0, 10, 1), "gold render size 0x10 must be positive"},
      {small_settings(8, -3, 1), "gold render size 8x-3 must be positive"},
      {small_settings(8, 8, 0), "samples per pixel must be at least 1, not 0"},
      {bounces, "max bounces must not be negative, not -1"},
      {roulette, "roulette_after must not be negative, not -2"}};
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

}  // namespace
}  // namespace rayfold
