// trace_into_texture against analytic answers (a Lambertian quad under a directional light),
// its texel-space coverage (footprint edges, repeat addressing, overlap order, zero-area
// triangles), render_gold at the same surface points, determinism, and bad requests.

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "engine/core/error.h"
#include "engine/trace/gold_renderer.h"
#include "engine/trace/texture_tracer.h"
#include "tests/support/test_scenes.h"

namespace rayfold {
namespace {

using test::add_directional_light;
using test::add_object;

constexpr float kPi = std::numbers::pi_v<float>;
constexpr uint8_t kUnseen = 0xff;

TextureTraceRequest request_for(const Scene& scene, int object, uint32_t width, uint32_t height) {
  TextureTraceRequest r;
  r.object = static_cast<size_t>(object);
  r.width = width;
  r.height = height;
  r.texture_coordinates = scene.objects[r.object].mesh.uvs;
  r.eye = glm::vec3(0.0f, 0.0f, 3.0f);
  r.samples_per_texel = 16;
  r.seed = 7;
  r.threads = 2;
  return r;
}

const glm::vec3 kTowardsSun = glm::normalize(glm::vec3(0.3f, 0.2f, 1.0f));
constexpr float kSunLux = 2.0f;
const glm::vec3 kAlbedo(0.5f, 0.25f, 0.8f);

// A Lambertian quad (ior 1: no specular lobe) under the sun, alone in the scene: every BSDF
// sample escapes, so a texel's radiance is the light sample alone, L = ρ/π · E · cos θ, exactly
// up to float rounding.
Scene sunlit_quad(glm::mat4 transform = glm::mat4(1.0f)) {
  Scene scene;
  add_object(scene, "quad", test::make_quad(1.0f, 1.0f), test::lambert(kAlbedo), transform);
  add_directional_light(scene, kTowardsSun, kSunLux);
  return scene;
}

glm::vec3 sunlit_radiance(glm::vec3 normal) {
  return kAlbedo * (kSunLux * std::max(0.0f, glm::dot(kTowardsSun, normal)) / kPi);
}

void expect_near_relative(glm::vec3 actual, glm::vec3 expected, float relative, const std::string& where) {
  for (int c = 0; c < 3; ++c) ASSERT_NEAR(actual[c], expected[c], relative * expected[c]) << where << " channel " << c;
}

TEST(TextureTracer, SunlitLambertianQuadIsAlbedoTimesIrradianceOverPi) {
  // Rotated and moved, so the object's transform must reach the normal (the light is distant,
  // so only the normal matters).
  const glm::mat4 transform =
      glm::translate(glm::mat4(1.0f), {0.5f, -1.0f, 0.2f}) * glm::rotate(glm::mat4(1.0f), 0.4f, {0, 1, 0});
  const Scene scene = sunlit_quad(transform);
  const glm::vec3 normal = glm::normalize(glm::vec3(transform * glm::vec4(0, 0, 1, 0)));
  const glm::vec3 expected = sunlit_radiance(normal);
  ASSERT_GT(expected.b, 0.3f);

  const TextureTraceRequest request = request_for(scene, 0, 24, 12);  // not square: width and height apart
  const TracedTexture t = trace_into_texture(scene, request, GoldRenderSettings());
  ASSERT_EQ(t.diffuse.width(), 24);
  ASSERT_EQ(t.diffuse.height(), 12);
  ASSERT_EQ(t.specular.width(), 24);
  ASSERT_EQ(t.specular.height(), 12);
  for (int y = 0; y < 12; ++y) {
    for (int x = 0; x < 24; ++x) {
      const std::string where = fmt::format("texel ({}, {})", x, y);
      // The uv square is the whole texture, its diagonal shared by the two triangles.
      ASSERT_EQ(t.diffuse.at(x, y).a, 1.0f) << where;
      ASSERT_EQ(t.specular.at(x, y).a, 1.0f) << where;
      expect_near_relative(glm::vec3(t.diffuse.at(x, y)), expected, 1e-5f, where);
      ASSERT_EQ(glm::vec3(t.specular.at(x, y)), glm::vec3(0.0f)) << where;
    }
  }
}

// Texture coordinates putting triangle 0 of the quad on the texture's upper-left half
// (u + v ≤ 1) and triangle 1 on a line (no texture area: it covers nothing).
std::vector<glm::vec2> half_texture_coordinates(glm::vec2 shift) {
  return {glm::vec2(0, 0) + shift, glm::vec2(1, 0) + shift, glm::vec2(0, 1) + shift, glm::vec2(0, 1) + shift};
}

// Which part of texel (x, y) of an n×n texture the upper-left half covers: 1 all, 0 none,
// 0.5 the diagonal texels the edge u + v = 1 cuts in half.
double half_coverage(int x, int y, int n) {
  if (x + y <= n - 2) return 1.0;
  if (x + y >= n) return 0.0;
  return 0.5;
}

void expect_half_texture(const TracedTexture& t, int n, int strata, int shift_x) {
  const glm::vec3 lit = sunlit_radiance(glm::vec3(0, 0, 1));
  int diagonal = 0;
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const std::string where = fmt::format("texel ({}, {})", x, y);
      const double expected = half_coverage(((x - shift_x) % n + n) % n, y, n);
      const glm::vec4 d = t.diffuse.at(x, y), s = t.specular.at(x, y);
      ASSERT_EQ(d.a, s.a) << where;
      if (expected == 0.0) {
        ASSERT_EQ(d, glm::vec4(0.0f)) << where << ": off the surface, no alpha and no radiance";
        ASSERT_EQ(s, glm::vec4(0.0f)) << where;
        continue;
      }
      if (expected == 1.0) {
        ASSERT_EQ(d.a, 1.0f) << where;
      } else {
        // Stratified subsamples: of the n×n strata the edge cuts diagonally, those below it
        // are in, those above out, and the cut ones fall either way.
        ++diagonal;
        const float k = static_cast<float>(strata);
        ASSERT_GE(d.a, (k * (k - 1.0f) / 2.0f) / (k * k)) << where;
        ASSERT_LE(d.a, (k * (k + 1.0f) / 2.0f) / (k * k)) << where;
      }
      // A mean over the covered subsamples only, so partial coverage does not darken it.
      expect_near_relative(glm::vec3(d), lit, 1e-5f, where);
    }
  }
  EXPECT_EQ(diagonal, n);
}

TEST(TextureTracer, TexelsOffTheFootprintHaveNoAlphaAndEdgeTexelsAFraction) {
  const Scene scene = sunlit_quad();
  TextureTraceRequest request = request_for(scene, 0, 16, 16);
  request.texture_coordinates = half_texture_coordinates(glm::vec2(0.0f));
  expect_half_texture(trace_into_texture(scene, request, GoldRenderSettings()), 16, 4, 0);
}

// Texel levels: an unseen texel is not traced, one seen only through level l takes
// samples_per_texel / 4^l subsamples (its alpha on an edge moves in steps of that count), and
// a level-0 texel is traced exactly as without levels.
TEST(TextureTracer, TexelLevelsSkipUnseenTexelsAndThinCoarseOnes) {
  const Scene scene = sunlit_quad();
  TextureTraceRequest request = request_for(scene, 0, 16, 16);
  request.texture_coordinates = half_texture_coordinates(glm::vec2(0.0f));
  const TracedTexture all = trace_into_texture(scene, request, GoldRenderSettings());
  request.texel_levels.assign(16 * 16, 0);
  for (int x = 0; x < 16; ++x) {
    request.texel_levels[size_t(3 * 16 + x)] = kUnseen;   // row 3 unseen
    request.texel_levels[size_t(x * 16 + (15 - x))] = 2;  // the diagonal, cut in half, at level 2
  }
  const TracedTexture some = trace_into_texture(scene, request, GoldRenderSettings());
  int diagonal_alphas_off_quarters = 0;
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      const std::string where = fmt::format("texel ({}, {})", x, y);
      if (y == 3) {
        ASSERT_EQ(some.diffuse.at(x, y), glm::vec4(0.0f)) << where << ": unseen, not traced";
      } else if (x + y == 15) {
        // 16 / 4² = 1 subsample: the texel is in or out, never a fraction.
        const float a = some.diffuse.at(x, y).a;
        ASSERT_TRUE(a == 0.0f || a == 1.0f) << where << " alpha " << a;
        if (all.diffuse.at(x, y).a != 0.0f && all.diffuse.at(x, y).a != 1.0f) ++diagonal_alphas_off_quarters;
      } else {
        ASSERT_EQ(some.diffuse.at(x, y), all.diffuse.at(x, y)) << where;
        ASSERT_EQ(some.specular.at(x, y), all.specular.at(x, y)) << where;
      }
    }
  EXPECT_GT(diagonal_alphas_off_quarters, 8) << "at 16 subsamples the cut diagonal texels have fractional alpha";
}

TEST(TextureTracer, CoordinatesOutsideTheUnitSquareRepeat) {
  const Scene scene = sunlit_quad();
  TextureTraceRequest request = request_for(scene, 0, 16, 16);
  // Whole repeats away: the same footprint.
  request.texture_coordinates = half_texture_coordinates(glm::vec2(3.0f, -2.0f));
  expect_half_texture(trace_into_texture(scene, request, GoldRenderSettings()), 16, 4, 0);
  // Half a repeat across: the triangle straddles u = 1 and wraps round to the left edge.
  request.texture_coordinates = half_texture_coordinates(glm::vec2(0.5f, 1.0f));
  expect_half_texture(trace_into_texture(scene, request, GoldRenderSettings()), 16, 4, 8);
}

TEST(TextureTracer, OverlappingTrianglesTakeTheFirstInIndexOrder) {
  // Two triangles on the same texel-space footprint: one facing the sun, one on a wall it
  // cannot light (the eye is on the wall's dark side).
  Mesh mesh;
  mesh.positions = {{-1, -1, 0}, {1, -1, 0}, {-1, 1, 0}, {5, -1, -1}, {5, 1, -1}, {5, -1, 1}};
  mesh.indices = {0, 1, 2, 3, 4, 5};
  Scene scene;
  add_object(scene, "pair", mesh, test::lambert(kAlbedo));
  add_directional_light(scene, kTowardsSun, kSunLux);
  const glm::vec2 tri[3] = {{0, 0}, {1, 0}, {0, 1}};
  TextureTraceRequest request = request_for(scene, 0, 8, 8);
  request.texture_coordinates = {tri[0], tri[1], tri[2], tri[0], tri[1], tri[2]};
  GoldRenderSettings direct_only;
  direct_only.max_bounces = 0;  // the wall's dark side would otherwise see the lit triangle
  const TracedTexture lit_first = trace_into_texture(scene, request, direct_only);
  expect_near_relative(glm::vec3(lit_first.diffuse.at(1, 1)), sunlit_radiance(glm::vec3(0, 0, 1)), 1e-5f, "lit first");

  scene.objects[0].mesh.indices = {3, 4, 5, 0, 1, 2};
  const TracedTexture dark_first = trace_into_texture(scene, request, direct_only);
  EXPECT_EQ(dark_first.diffuse.at(1, 1), glm::vec4(0, 0, 0, 1)) << "the wall's dark side";
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) ASSERT_EQ(lit_first.diffuse.at(x, y).a, dark_first.diffuse.at(x, y).a) << x << "," << y;
}

// A glossy plastic square lit by an area lamp and a spherical light beside it, seen straight on
// by a camera whose view it exactly fills: pixel (x, y) and texel (x, y) then cover the same
// part of the surface (a plane parallel to the image maps to it affinely).
struct FacingScene {
  Scene scene;
  static constexpr float kDistance = 2.0f;

  FacingScene() {
    Material plastic;
    plastic.base_color = glm::vec4(0.6f, 0.4f, 0.3f, 1.0f);
    plastic.metallic = 0.0f;
    plastic.roughness = 0.4f;
    add_object(scene, "plastic", test::make_quad(1.0f, 1.0f), plastic);
    // The lamp faces the square from outside the camera's view; its highlight is in view.
    add_object(scene, "lamp", test::make_quad(0.5f, 0.5f), test::emitter(glm::vec3(3.0f)),
               glm::translate(glm::mat4(1.0f), {1.2f, 0.3f, 1.2f}) * glm::rotate(glm::mat4(1.0f), -2.36f, {0, 1, 0}));
    test::add_point_light(scene, {-1.5f, -0.8f, 1.0f}, glm::vec3(1.5f), 0.1f);
    test::add_camera(scene, {0.0f, 0.0f, kDistance}, glm::vec3(0.0f), 2.0f * std::atan(1.0f / kDistance));
  }
};

// Mean and standard error of the mean of per-texel values (texels are independent estimates).
struct Estimate {
  double mean = 0.0, standard_error = 0.0;
  size_t count = 0;
};

Estimate estimate(const std::vector<double>& values) {
  Estimate e;
  e.count = values.size();
  if (e.count < 2) return e;
  double sum = 0.0, sum_sq = 0.0;
  for (double v : values) {
    sum += v;
    sum_sq += v * v;
  }
  e.mean = sum / static_cast<double>(e.count);
  const double variance = (sum_sq - sum * e.mean) / static_cast<double>(e.count - 1);
  e.standard_error = std::sqrt(std::max(0.0, variance) / static_cast<double>(e.count));
  return e;
}

double grey(glm::vec4 v) { return (double(v.r) + double(v.g) + double(v.b)) / 3.0; }

TEST(TextureTracer, AgreesWithTheGoldRenderWhereTheCameraSeesTheSurface) {
  const FacingScene facing;
  const Scene& scene = facing.scene;
  constexpr int kSize = 32;
  GoldRenderSettings settings;
  settings.width = kSize;
  settings.height = kSize;
  settings.samples_per_pixel = 256;
  settings.seed = 5;
  settings.threads = 2;
  const GoldLayers gold = render_gold(scene, scene.cameras[0], settings);

  TextureTraceRequest request = request_for(scene, 0, kSize, kSize);
  request.eye = glm::vec3(0.0f, 0.0f, FacingScene::kDistance);
  request.samples_per_texel = 256;
  const TracedTexture traced = trace_into_texture(scene, request, settings);

  // Per texel: traced − gold/coverage, where the camera sees nothing but the square.
  std::vector<double> diffuse_difference, specular_difference, diffuse_level, specular_level;
  const ObjectLayers& layer = gold.objects[0];
  for (int y = 0; y < kSize; ++y) {
    for (int x = 0; x < kSize; ++x) {
      ASSERT_EQ(traced.diffuse.at(x, y).a, 1.0f);
      const float coverage = layer.coverage.at(x, y).r;
      if (coverage != 1.0f) continue;
      diffuse_difference.push_back(grey(traced.diffuse.at(x, y)) - grey(layer.diffuse.at(x, y)) / coverage);
      specular_difference.push_back(grey(traced.specular.at(x, y)) - grey(layer.specular.at(x, y)) / coverage);
      diffuse_level.push_back(grey(traced.diffuse.at(x, y)));
      specular_level.push_back(grey(traced.specular.at(x, y)));
    }
  }
  const Estimate diffuse = estimate(diffuse_difference), specular = estimate(specular_difference);
  const Estimate diffuse_mean = estimate(diffuse_level), specular_mean = estimate(specular_level);
  RecordProperty("diffuse_level", fmt::format("{:.5f}", diffuse_mean.mean));
  RecordProperty("diffuse_difference", fmt::format("{:.6f} ± {:.6f}", diffuse.mean, diffuse.standard_error));
  RecordProperty("specular_level", fmt::format("{:.5f}", specular_mean.mean));
  RecordProperty("specular_difference", fmt::format("{:.6f} ± {:.6f}", specular.mean, specular.standard_error));
  // The film filter reaches past the square at the image border; the rest is fully covered.
  ASSERT_GT(diffuse.count, 800u);
  ASSERT_GT(diffuse_mean.mean, 0.02);
  ASSERT_GT(specular_mean.mean, 0.005);
  // Both estimate the same radiance; only the gold pixel's Gaussian filter (against the
  // texel's box) differs, a blur far below the noise on a surface this smoothly lit. So the mean
  // difference is 0 within 3 standard errors, and within 1% of the level for the diffuse layer
  // and 2% for the noisier specular highlight (3 SE is about 0.7% and 1.9% of them here).
  EXPECT_NEAR(diffuse.mean, 0.0, 3.0 * diffuse.standard_error) << "diffuse level " << diffuse_mean.mean;
  EXPECT_NEAR(specular.mean, 0.0, 3.0 * specular.standard_error) << "specular level " << specular_mean.mean;
  EXPECT_LT(std::abs(diffuse.mean), 0.01 * diffuse_mean.mean);
  EXPECT_LT(std::abs(specular.mean), 0.02 * specular_mean.mean);
}

void expect_identical(const Image& a, const Image& b, const std::string& what) {
  ASSERT_EQ(a.pixel_count(), b.pixel_count()) << what;
  EXPECT_EQ(std::memcmp(a.floats().data(), b.floats().data(), a.floats().size_bytes()), 0) << what << " differs";
}

TEST(TextureTracer, SameBitsForAnyThreadCount) {
  const FacingScene facing;
  TextureTraceRequest request = request_for(facing.scene, 0, 40, 24);  // partial tiles of 16×16
  request.samples_per_texel = 4;
  request.threads = 2;
  const TracedTexture two = trace_into_texture(facing.scene, request, GoldRenderSettings());
  request.threads = 1;
  const TracedTexture one = trace_into_texture(facing.scene, request, GoldRenderSettings());
  expect_identical(two.diffuse, one.diffuse, "diffuse");
  expect_identical(two.specular, one.specular, "specular");

  request.seed += 1;
  const TracedTexture other = trace_into_texture(facing.scene, request, GoldRenderSettings());
  EXPECT_NE(std::memcmp(one.diffuse.floats().data(), other.diffuse.floats().data(), one.diffuse.floats().size_bytes()),
            0)
      << "another seed is another estimate";
}

void expect_internal_error(const Scene& scene, const TextureTraceRequest& request, const std::string& what) {
  try {
    trace_into_texture(scene, request, GoldRenderSettings());
    ADD_FAILURE() << what << ": expected an internal error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Internal) << what << ": " << e.what();
  }
}

TEST(TextureTracer, RejectsBadRequests) {
  const Scene scene = sunlit_quad();
  const TextureTraceRequest good = request_for(scene, 0, 8, 8);
  TextureTraceRequest r = good;
  r.texture_coordinates.pop_back();
  expect_internal_error(scene, r, "one texture coordinate short");
  r = good;
  r.width = 0;
  expect_internal_error(scene, r, "zero width");
  r = good;
  r.height = 0;
  expect_internal_error(scene, r, "zero height");
  r = good;
  r.object = 1;
  expect_internal_error(scene, r, "object out of range");
  r = good;
  r.samples_per_texel = 0;
  expect_internal_error(scene, r, "no samples");
  r = good;
  r.texture_coordinates[2].x = std::numeric_limits<float>::quiet_NaN();
  expect_internal_error(scene, r, "NaN coordinate");
}

}  // namespace
}  // namespace rayfold
