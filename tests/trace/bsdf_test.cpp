// The BSDF and sampling building blocks: Fresnel against the textbook angle form, lobe sampling
// consistent with evaluation (the estimator sample() feeds the tracer is unbiased), energy
// conservation, and the stratification permutation.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "engine/trace/bsdf.h"
#include "engine/trace/sampling.h"

namespace rayfold {
namespace {

// Fresnel's equations in terms of the angles (a different form from the one under test).
double fresnel_from_angles(double theta_i, double eta) {
  const double theta_t = std::asin(std::sin(theta_i) / eta);
  const double rs = std::sin(theta_i - theta_t) / std::sin(theta_i + theta_t);
  const double rp = std::tan(theta_i - theta_t) / std::tan(theta_i + theta_t);
  return 0.5 * (rs * rs + rp * rp);
}

TEST(Fresnel, NormalIncidenceIsFourPercentForIor15) {
  EXPECT_NEAR(fresnel_dielectric(1.0f, 1.5f), 0.04f, 1e-6f);
  EXPECT_NEAR(fresnel_dielectric(-1.0f, 1.5f), 0.04f, 1e-6f);  // from inside: the same at normal incidence
  EXPECT_NEAR(fresnel_dielectric(1.0f, 1.0f), 0.0f, 1e-7f);
}

TEST(Fresnel, MatchesTheAngleFormAndTotalInternalReflection) {
  for (double degrees : {10.0, 30.0, 45.0, 60.0, 80.0, 89.0}) {
    const double theta = degrees * std::numbers::pi / 180.0;
    EXPECT_NEAR(fresnel_dielectric(static_cast<float>(std::cos(theta)), 1.5f), fresnel_from_angles(theta, 1.5), 2e-6)
        << degrees << "°";
  }
  // Inside glass beyond the critical angle asin(1/1.5) = 41.8°: everything reflects.
  EXPECT_EQ(fresnel_dielectric(-std::cos(0.8f), 1.5f), 1.0f);
  EXPECT_LT(fresnel_dielectric(-std::cos(0.7f), 1.5f), 1.0f);
}

SurfacePoint flat_point() {
  SurfacePoint p;
  p.object = 0;
  p.geometric_normal = p.shading_normal = glm::vec3(0.0f, 0.0f, 1.0f);
  return p;
}

glm::vec3 direction_at(float theta) { return {std::sin(theta), 0.0f, std::cos(theta)}; }

struct Estimates {
  glm::dvec3 sampled{0.0}, sampled_sq{0.0};  // E[f cos / pdf] from sample()
  glm::dvec3 uniform{0.0}, uniform_sq{0.0};  // E[f cos / (1/2π)] with uniform hemisphere directions
  int n = 0;
};

Estimates estimate_albedo(const MaterialPoint& material, glm::vec3 wo, int n) {
  const Bsdf bsdf(material, flat_point(), wo);
  Rng rng(12345);
  Estimates e;
  e.n = n;
  for (int i = 0; i < n; ++i) {
    if (const auto s = bsdf.sample(rng.uniform(), rng.uniform2()); s && !s->delta) {
      const glm::dvec3 w(s->weight_diffuse + s->weight_specular);
      e.sampled += w;
      e.sampled_sq += w * w;
      // pdf() must be the density sample() draws from, or MIS weights would be wrong.
      EXPECT_NEAR(bsdf.pdf(s->wi), s->pdf, 1e-3f * s->pdf);
    }
    // Uniform over the hemisphere, or over the sphere where light is also transmitted.
    const bool sphere = material.transmission > 0.0f;
    const glm::vec2 u = rng.uniform2();
    const float z = sphere ? 2.0f * u.x - 1.0f : u.x, r = std::sqrt(std::max(0.0f, 1.0f - z * z));
    const float phi = 2.0f * kPi * u.y;
    const glm::vec3 wi(r * std::cos(phi), r * std::sin(phi), z);
    const BsdfValue f = bsdf.eval(wi);
    const glm::dvec3 w = glm::dvec3(f.diffuse + f.specular) * double(std::abs(z) * (sphere ? 4.0f : 2.0f) * kPi);
    e.uniform += w;
    e.uniform_sq += w * w;
  }
  return e;
}

void expect_consistent(const MaterialPoint& material, float theta, const char* what) {
  const int n = 200000;
  const Estimates e = estimate_albedo(material, direction_at(theta), n);
  for (int c = 0; c < 3; ++c) {
    const double ms = e.sampled[c] / n, mu = e.uniform[c] / n;
    const double vs = std::max(0.0, e.sampled_sq[c] / n - ms * ms), vu = std::max(0.0, e.uniform_sq[c] / n - mu * mu);
    const double se = std::sqrt((vs + vu) / n);
    // Both estimate the directional albedo ∫ f cos dω: equal within 4 standard errors.
    EXPECT_NEAR(ms, mu, 4.0 * se + 1e-4) << what << " θ=" << theta << " channel " << c;
    EXPECT_LE(ms, 1.0 + 4.0 * std::sqrt(vs / n)) << what << ": no energy gain";
  }
}

TEST(Bsdf, SamplingMatchesEvaluation) {
  MaterialPoint lambert{.base_color = glm::vec3(0.8f, 0.5f, 0.2f), .metallic = 0.0f, .roughness = 1.0f, .ior = 1.0f};
  MaterialPoint plastic{.base_color = glm::vec3(0.3f, 0.6f, 0.9f), .metallic = 0.0f, .roughness = 0.4f};
  MaterialPoint metal{.base_color = glm::vec3(0.95f, 0.7f, 0.4f), .metallic = 1.0f, .roughness = 0.3f};
  MaterialPoint shiny{.base_color = glm::vec3(1.0f), .metallic = 1.0f, .roughness = 0.2f};
  MaterialPoint frosted{.base_color = glm::vec3(0.9f, 1.0f, 0.8f),
                        .metallic = 0.0f,
                        .roughness = 0.3f,
                        .transmission = 1.0f};
  MaterialPoint satin_glass{
      .base_color = glm::vec3(1.0f), .metallic = 0.0f, .roughness = 0.7f, .transmission = 0.6f, .ior = 1.33f};
  for (float theta : {0.1f, 0.7f, 1.3f}) {
    expect_consistent(lambert, theta, "lambert");
    expect_consistent(plastic, theta, "plastic");
    expect_consistent(metal, theta, "metal");
    expect_consistent(shiny, theta, "shiny metal");
    expect_consistent(frosted, theta, "rough glass");
    expect_consistent(satin_glass, theta, "rough, partly transmissive");
  }
}

// Rough glass from inside (wo below the glTF front side, η = 1/1.5): a white rough dielectric
// loses no energy, so its directional albedo, reflection plus transmission, is 1 − (the energy
// single-scattering GGX misses, a few percent at roughness 0.3) — and never above 1, nor below
// 0.9 here; with the 1/η² of radiance leaving the denser medium undone (×η² = 1/2.25 inside).
TEST(Bsdf, RoughGlassConservesEnergyFromBothSides) {
  MaterialPoint frosted{.base_color = glm::vec3(1.0f), .metallic = 0.0f, .roughness = 0.3f, .transmission = 1.0f};
  for (bool inside : {false, true}) {
    SurfacePoint p = flat_point();
    if (inside) p.geometric_normal = p.shading_normal = glm::vec3(0.0f, 0.0f, -1.0f);
    const Bsdf bsdf(frosted, p, direction_at(0.4f));
    ASSERT_TRUE(bsdf.has_non_delta());
    ASSERT_FALSE(bsdf.smooth_transmission());
    Rng rng(11);
    double reflected = 0.0, transmitted = 0.0;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
      const auto s = bsdf.sample(rng.uniform(), rng.uniform2());
      if (!s) continue;
      EXPECT_FALSE(s->delta);
      EXPECT_NEAR(bsdf.pdf(s->wi), s->pdf, 2e-3f * s->pdf);
      (s->transmitted ? transmitted : reflected) += s->weight_specular.x * (s->transmitted ? s->eta * s->eta : 1.0f);
    }
    const double albedo = (reflected + transmitted) / n;
    EXPECT_GT(albedo, 0.9) << (inside ? "inside" : "outside");
    EXPECT_LT(albedo, 1.0 + 0.01) << (inside ? "inside" : "outside");
    EXPECT_GT(transmitted, reflected) << (inside ? "inside" : "outside");
  }
}

TEST(Bsdf, LambertAlbedoIsTheBaseColour) {
  // ior 1: no specular lobe, so the directional albedo is exactly the base colour.
  MaterialPoint lambert{.base_color = glm::vec3(0.5f), .metallic = 0.0f, .roughness = 1.0f, .ior = 1.0f};
  const Bsdf bsdf(lambert, flat_point(), direction_at(0.4f));
  Rng rng(7);
  for (int i = 0; i < 1000; ++i) {
    const auto s = bsdf.sample(rng.uniform(), rng.uniform2());
    ASSERT_TRUE(s);
    EXPECT_NEAR(s->weight_diffuse.x, 0.5f, 1e-5f);  // cosine sampling cancels f·cos/pdf exactly
    EXPECT_EQ(s->weight_specular, glm::vec3(0.0f));
  }
}

TEST(Bsdf, MirrorAndGlassAreDeltaSpecular) {
  const glm::vec3 wo = direction_at(0.5f);
  MaterialPoint mirror{.base_color = glm::vec3(0.9f), .metallic = 1.0f, .roughness = 0.0f};
  const Bsdf m(mirror, flat_point(), wo);
  EXPECT_FALSE(m.has_non_delta());
  const auto s = m.sample(0.5f, {0.5f, 0.5f});
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->delta);
  EXPECT_NEAR(glm::dot(s->wi, glm::vec3(-wo.x, -wo.y, wo.z)), 1.0f, 1e-6f);
  EXPECT_EQ(s->weight_diffuse, glm::vec3(0.0f));

  MaterialPoint glass{.base_color = glm::vec3(1.0f), .metallic = 0.0f, .roughness = 0.0f, .transmission = 1.0f};
  const Bsdf g(glass, flat_point(), glm::vec3(0.0f, 0.0f, 1.0f));
  int reflected = 0;
  const int n = 100000;
  Rng rng(3);
  for (int i = 0; i < n; ++i) {
    const auto t = g.sample(rng.uniform(), rng.uniform2());
    ASSERT_TRUE(t);
    EXPECT_TRUE(t->delta);
    if (!t->transmitted) {
      ++reflected;
      EXPECT_NEAR(t->weight_specular.x, 1.0f, 1e-5f);
    } else {
      EXPECT_NEAR(t->wi.z, -1.0f, 1e-6f);  // normal incidence refracts straight through
      EXPECT_NEAR(t->weight_specular.x, 1.0f / (1.5f * 1.5f), 1e-5f);
    }
  }
  // Reflection is chosen with probability F = 0.04: binomial standard error 0.0006.
  EXPECT_NEAR(static_cast<double>(reflected) / n, 0.04, 0.0025);
}

// Burley's construction keeps the net property of Sobol's points under scrambling and shuffling:
// any power-of-two prefix of a pixel's samples has one point in every elementary interval of a
// group's first two dimensions, and one in each of 2^m equal intervals of every dimension alone.
TEST(Sampling, PathSamplesArePowerOfTwoNets) {
  for (uint64_t key : {uint64_t{0}, uint64_t{12345}, hash_sample(7, 3, 4, ~0u)}) {
    for (uint32_t group : {0u, 1u, 9u}) {
      for (int m : {2, 4, 6, 8}) {
        const uint32_t n = 1u << m;
        std::vector<glm::vec4> points;
        for (uint32_t i = 0; i < n; ++i) points.push_back(PathSample(key, i).group(group));
        for (int a = 0; a <= m; ++a) {  // elementary intervals of 2^-a × 2^-(m-a)
          std::vector<int> counts(n, 0);
          for (const glm::vec4& p : points) {
            const auto cx = static_cast<uint32_t>(p.x * float(1u << a));
            const auto cy = static_cast<uint32_t>(p.y * float(1u << (m - a)));
            ++counts[(cy << a) | cx];
          }
          ASSERT_EQ(*std::min_element(counts.begin(), counts.end()), 1)
              << "key " << key << ", group " << group << ", 2^" << m << " points, intervals 2^-" << a;
          ASSERT_EQ(*std::max_element(counts.begin(), counts.end()), 1);
        }
        for (int d = 0; d < 4; ++d) {
          std::set<uint32_t> strata;
          for (const glm::vec4& p : points) {
            ASSERT_GE(p[d], 0.0f);
            ASSERT_LT(p[d], 1.0f);
            strata.insert(static_cast<uint32_t>(p[d] * float(n)));
          }
          EXPECT_EQ(strata.size(), n) << "dimension " << d << " of group " << group << " at 2^" << m;
        }
      }
    }
  }
}

// Different pixels and different groups of one sample get different, uncorrelated numbers:
// the first two dimensions' sample correlation over many pixels is near 0 (σ ≈ 1/√N = 0.01).
TEST(Sampling, PathSampleGroupsAndPixelsAreDecorrelated) {
  constexpr int kPixels = 10000;
  double sum_xy = 0, sum_x = 0, sum_y = 0, sum_xx = 0, sum_yy = 0;
  for (int p = 0; p < kPixels; ++p) {
    const PathSample u(hash_sample(1, uint32_t(p), 0, ~0u), 3);
    const double x = u.group(1).x, y = u.group(2).x;
    sum_x += x, sum_y += y, sum_xy += x * y, sum_xx += x * x, sum_yy += y * y;
  }
  const double n = kPixels;
  const double cov = sum_xy / n - sum_x / n * sum_y / n;
  const double r = cov / std::sqrt((sum_xx / n - sum_x * sum_x / n / n) * (sum_yy / n - sum_y * sum_y / n / n));
  EXPECT_LT(std::abs(r), 0.04);
  EXPECT_NEAR(sum_x / n, 0.5, 0.01);  // uniform over pixels: standard error 0.003
}

TEST(Sampling, DiscreteDistributionFollowsItsWeights) {
  const double weights[] = {1.0, 0.0, 3.0};
  const DiscreteDistribution d(weights);
  EXPECT_FLOAT_EQ(d.probability(0), 0.25f);
  EXPECT_FLOAT_EQ(d.probability(1), 0.0f);
  EXPECT_EQ(d.sample(0.0f), 0u);
  EXPECT_EQ(d.sample(0.2499f), 0u);
  EXPECT_EQ(d.sample(0.25f), 2u);  // never the empty bin
  EXPECT_EQ(d.sample(0x1.fffffep-1f), 2u);
  EXPECT_TRUE(DiscreteDistribution(std::span<const double>{}).empty());
}

}  // namespace

// The player modulates a reflector's maps by Schlick's terms of its material (scene.h); they
// must be the reflection lobe's Fresnel weight the renderer gives the gold reflection layers.
TEST(Bsdf, ReflectanceIsTheMaterialsSchlickTerms) {
  for (const MaterialPoint& m : {MaterialPoint{{0.95f, 0.64f, 0.54f}, 1.0f, 0.05f, 0.0f, 1.5f},
                                 MaterialPoint{{0.2f, 0.5f, 0.8f}, 0.0f, 0.1f, 0.0f, 1.5f},
                                 MaterialPoint{{0.7f, 0.7f, 0.7f}, 0.4f, 0.2f, 0.3f, 1.33f}}) {
    Material material;
    material.base_color = glm::vec4(m.base_color, 1.0f);
    material.metallic = m.metallic;
    material.roughness = m.roughness;
    material.transmission = m.transmission;
    material.ior = m.ior;
    const SchlickTerms schlick = reflection_schlick(material, m.base_color);
    for (float theta : {0.0f, 0.5f, 1.0f, 1.4f}) {
      const Bsdf bsdf(m, flat_point(), direction_at(theta));
      const float s = std::pow(1.0f - std::cos(theta), 5.0f);
      const glm::vec3 expected = schlick.f0 + (schlick.f90 - schlick.f0) * s;
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(bsdf.reflectance()[c], expected[c], 1e-5f) << theta;
    }
  }
}

}  // namespace rayfold
