// Environment-map impostors: the least axis-aligned ellipsoid against closed forms and against
// perturbed rivals, ray exits against the surfaces' equations, the area-weighted centroid.

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <glm/geometric.hpp>

#include "engine/core/error.h"
#include "engine/scene/impostor.h"

namespace rayfold {
namespace {

// Σ ((p − c)/a)² of the fitted ellipsoid: ≤ 1 inside.
double ellipsoid_level(const Impostor& e, const glm::vec3& p) {
  const glm::dvec3 d = (glm::dvec3(p) - glm::dvec3(e.center)) / glm::dvec3(e.half_extent);
  return glm::dot(d, d);
}

TEST(Impostor, EllipsoidThroughABoxsCornersHasTheClosedFormAxes) {
  // The eight corners of a 1 × 2 × 3 half-sized box share their squared offsets s = (1, 4, 9):
  // maximising Σ log uₖ under u·s ≤ 1 gives uₖ = 1/(3 sₖ), semi-axes √3 times the box's.
  std::vector<glm::vec3> corners;
  for (int i = 0; i < 8; ++i) corners.push_back({i & 1 ? 1.0f : -1.0f, i & 2 ? 2.0f : -2.0f, i & 4 ? 3.0f : -3.0f});
  const Impostor e = fit_ellipsoid(corners, glm::vec3(0.0f));
  EXPECT_EQ(e.shape, ImpostorShape::Ellipsoid);
  const float r3 = std::sqrt(3.0f);
  EXPECT_NEAR(e.half_extent.x, r3 * 1.0f, 1e-5f);
  EXPECT_NEAR(e.half_extent.y, r3 * 2.0f, 1e-5f);
  EXPECT_NEAR(e.half_extent.z, r3 * 3.0f, 1e-5f);
}

TEST(Impostor, EllipsoidOfPointsOnAnEllipsoidIsThatEllipsoid) {
  const glm::vec3 axes(0.5f, 1.5f, 3.0f), center(1.0f, -2.0f, 0.25f);
  std::mt19937 rng(5);
  std::normal_distribution<float> normal;
  std::vector<glm::vec3> points;
  for (int i = 0; i < 2000; ++i) {
    const glm::vec3 n = glm::normalize(glm::vec3(normal(rng), normal(rng), normal(rng)));
    points.push_back(center + n * axes);
  }
  const Impostor e = fit_ellipsoid(points, center);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(e.half_extent[k] / axes[k], 1.0f, 2e-3f) << "axis " << k;
}

TEST(Impostor, EllipsoidHoldsEveryPointAndNoPerturbedRivalIsSmaller) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
  std::vector<glm::vec3> points;
  for (int i = 0; i < 500; ++i) points.push_back({2.0f * uniform(rng), uniform(rng), 0.3f * uniform(rng)});
  const glm::vec3 center(0.1f, 0.0f, -0.05f);
  const Impostor e = fit_ellipsoid(points, center);
  double worst = 0.0;
  for (const glm::vec3& p : points) worst = std::max(worst, ellipsoid_level(e, p));
  EXPECT_LE(worst, 1.0 + 1e-5);
  EXPECT_GE(worst, 1.0 - 1e-5);  // the farthest point is on the surface
  // Any other aspect, scaled to hold the points, is at least as large (to the fit's ε).
  std::uniform_real_distribution<float> tilt(-0.2f, 0.2f);
  for (int trial = 0; trial < 200; ++trial) {
    Impostor rival = e;
    for (int k = 0; k < 3; ++k) rival.half_extent[k] *= std::exp(tilt(rng));
    double level = 0.0;
    for (const glm::vec3& p : points) level = std::max(level, ellipsoid_level(rival, p));
    rival.half_extent *= float(std::sqrt(level));
    EXPECT_GE(rival.volume(), e.volume() * (1.0f - 1e-4f)) << "trial " << trial;
  }
}

TEST(Impostor, EllipsoidOfAFlatPointSetIsFlat) {
  const std::vector<glm::vec3> points = {{1, 0, 0}, {-1, 0, 0}, {0, 2, 0}, {0, -2, 0}};
  const Impostor e = fit_ellipsoid(points, glm::vec3(0.0f));
  EXPECT_NEAR(e.half_extent.x, 1.0f, 1e-5f);
  EXPECT_NEAR(e.half_extent.y, 2.0f, 1e-5f);
  EXPECT_EQ(e.half_extent.z, 0.0f);
  EXPECT_THROW(fit_ellipsoid(std::vector<glm::vec3>{{NAN, 0, 0}}, glm::vec3(0.0f)), Error);
}

TEST(Impostor, RaysFromInsideLeaveOnTheSurface) {
  std::mt19937 rng(3);
  std::normal_distribution<float> normal;
  const Impostor box{.shape = ImpostorShape::Box, .center = {1, 2, 3}, .half_extent = {1, 2, 4}};
  const Impostor sphere{.shape = ImpostorShape::Sphere, .center = {0, 1, 0}, .half_extent = glm::vec3(2.5f)};
  const Impostor ellipsoid{.shape = ImpostorShape::Ellipsoid, .center = {-1, 0, 1}, .half_extent = {0.5f, 1, 3}};
  for (int trial = 0; trial < 100; ++trial) {
    const glm::vec3 d(normal(rng), normal(rng), normal(rng));
    const glm::vec3 offset = 0.3f * glm::vec3(normal(rng), normal(rng), normal(rng)) * 0.5f;
    for (const Impostor* i : {&box, &sphere, &ellipsoid}) {
      const glm::vec3 from = i->center + offset * i->half_extent;
      const std::optional<glm::vec3> hit = i->exit_point(from, d);
      ASSERT_TRUE(hit.has_value());
      // Ahead of the start, along the ray.
      const glm::vec3 along = *hit - from;
      EXPECT_GT(glm::dot(along, d), 0.0f);
      EXPECT_LT(glm::length(glm::cross(glm::normalize(along), glm::normalize(d))), 1e-4f);
      const glm::vec3 q = (*hit - i->center) / i->half_extent;
      if (i->shape == ImpostorShape::Box)
        EXPECT_NEAR(std::max({std::abs(q.x), std::abs(q.y), std::abs(q.z)}), 1.0f, 1e-5f);
      else EXPECT_NEAR(glm::dot(q, q), 1.0f, 1e-4f);
    }
  }
  // Along an axis the box's exit is its face; a ray outside an ellipsoid heading away misses it.
  EXPECT_EQ(box.exit_point(box.center, {0, 0, -1}), glm::vec3(1, 2, -1));
  EXPECT_FALSE(ellipsoid.exit_point({5, 0, 1}, {1, 0, 0}).has_value());
  EXPECT_FALSE(sphere.exit_point(sphere.center, glm::vec3(0.0f)).has_value());
}

TEST(Impostor, BoxAndSphereHoldThePoints) {
  const std::vector<glm::vec3> points = {{-1, 0, 2}, {3, 1, -2}, {0, 5, 0}};
  const Impostor box = fit_box(points, glm::vec3(0.5f));
  EXPECT_EQ(box.center, glm::vec3(1.0f, 2.5f, 0.0f));
  EXPECT_EQ(box.half_extent, glm::vec3(2.0f, 2.5f, 2.0f));
  EXPECT_EQ(box.origin, glm::vec3(0.5f));
  const Impostor sphere = fit_sphere(points, glm::vec3(0.0f));
  EXPECT_FLOAT_EQ(sphere.half_extent.x, 5.0f);
  EXPECT_THROW(fit_box({}, glm::vec3(0.0f)), Error);
}

TEST(Impostor, CentroidWeighsTrianglesByArea) {
  // A unit right triangle (area 0.5, centroid (1/3, 1/3, 0)) and one four times as large far off.
  const std::vector<glm::vec3> positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {10, 0, 0}, {12, 0, 0}, {10, 2, 0}};
  const std::vector<uint32_t> indices = {0, 1, 2, 3, 4, 5};
  const glm::vec3 c = area_weighted_centroid(positions, indices);
  const glm::vec3 expected =
      (0.5f * glm::vec3(1.0f / 3, 1.0f / 3, 0) + 2.0f * glm::vec3(32.0f / 3, 2.0f / 3, 0)) / 2.5f;
  EXPECT_NEAR(glm::length(c - expected), 0.0f, 1e-5f);
  EXPECT_THROW(area_weighted_centroid(positions, std::vector<uint32_t>{0, 1, 9}), Error);
}

TEST(ConvexHull, EveryFaceOfABoxIsOnItsHullAndADentsAreNot) {
  // A unit box of 8 corners and 12 triangles, then the same with its top face's centre pushed
  // down into the box: the four triangles around the dent leave the hull, the rest stay on it.
  std::vector<glm::vec3> p;
  for (int i = 0; i < 8; ++i) p.push_back({float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1)});
  const std::vector<uint32_t> box = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                                     2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  for (uint8_t on : convex_hull_triangles(p, box)) EXPECT_EQ(on, 1);

  // Top face (y = 1: corners 2, 3, 6, 7) split around a centre vertex 8 sunk to y = 0.7.
  p.push_back({0.5f, 0.7f, 0.5f});
  std::vector<uint32_t> dented;
  for (size_t t = 0; t < box.size(); t += 3)
    if (!(t / 3 == 6 || t / 3 == 7)) dented.insert(dented.end(), {box[t], box[t + 1], box[t + 2]});
  const size_t sides = dented.size() / 3;
  dented.insert(dented.end(), {2, 8, 3, 3, 8, 7, 7, 8, 6, 6, 8, 2});
  const std::vector<uint8_t> on = convex_hull_triangles(p, dented);
  for (size_t t = 0; t < sides; ++t) EXPECT_EQ(on[t], 1) << "side triangle " << t;
  for (size_t t = sides; t < on.size(); ++t) EXPECT_EQ(on[t], 0) << "dent triangle " << t;
}

}  // namespace
}  // namespace rayfold
