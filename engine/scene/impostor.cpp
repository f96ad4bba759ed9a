#include "engine/scene/impostor.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/geometric.hpp>

#include "engine/core/error.h"

namespace rayfold {

float Impostor::volume() const {
  const float extent = half_extent.x * half_extent.y * half_extent.z;
  return shape == ImpostorShape::Box ? 8.0f * extent : 4.0f / 3.0f * 3.14159265358979f * extent;
}

std::optional<glm::vec3> Impostor::exit_point(const glm::vec3& from, const glm::vec3& direction) const {
  const glm::dvec3 o = glm::dvec3(from) - glm::dvec3(center), d(direction);
  const glm::dvec3 h(half_extent);
  if (glm::dot(d, d) == 0.0) return std::nullopt;
  double t = 0.0;
  if (shape == ImpostorShape::Box) {
    // The nearest of the three far slab planes; from inside all of them lie ahead.
    t = INFINITY;
    for (int k = 0; k < 3; ++k)
      if (d[k] != 0.0) t = std::min(t, ((d[k] > 0.0 ? h[k] : -h[k]) - o[k]) / d[k]);
    if (!(t > 0.0) || !std::isfinite(t)) return std::nullopt;
  } else {
    // |o' + t·d'|² = 1 in the frame where the ellipsoid is the unit sphere; the far root.
    if (h.x <= 0.0 || h.y <= 0.0 || h.z <= 0.0) return std::nullopt;
    const glm::dvec3 os = o / h, ds = d / h;
    const double a = glm::dot(ds, ds), b = glm::dot(os, ds), c = glm::dot(os, os) - 1.0;
    const double discriminant = b * b - a * c;
    if (discriminant < 0.0) return std::nullopt;
    t = (-b + std::sqrt(discriminant)) / a;
    if (!(t > 0.0)) return std::nullopt;
  }
  return glm::vec3(glm::dvec3(center) + o + t * d);
}

glm::vec3 area_weighted_centroid(std::span<const glm::vec3> positions, std::span<const uint32_t> indices) {
  if (positions.empty()) throw bad_input("the centroid of a mesh without vertices");
  glm::dvec3 sum(0.0);
  double area = 0.0;
  for (size_t t = 0; t + 2 < indices.size(); t += 3) {
    if (std::max({indices[t], indices[t + 1], indices[t + 2]}) >= positions.size())
      throw bad_input("triangle {} names a vertex beyond the mesh's {}", t / 3, positions.size());
    const glm::dvec3 a(positions[indices[t]]), b(positions[indices[t + 1]]), c(positions[indices[t + 2]]);
    const double w = 0.5 * glm::length(glm::cross(b - a, c - a));
    sum += w * (a + b + c) / 3.0;
    area += w;
  }
  if (area > 0.0) return glm::vec3(sum / area);
  glm::dvec3 mean(0.0);
  for (const glm::vec3& p : positions) mean += glm::dvec3(p);
  return glm::vec3(mean / double(positions.size()));
}

// With sᵢ the squared offsets of point i per axis and uₖ = 1/aₖ² the inverse squared semi-axes,
// the ellipsoid holds point i when gᵢ = u·sᵢ ≤ 1, and its volume falls as Σ log uₖ rises: a
// concave maximisation under linear constraints. Its Lagrange dual weighs the points (λᵢ ≥ 0,
// Σλ = m, the axes the points span) with u = 1/M for Mₖ = Σ λᵢ sᵢₖ: a D-optimal design problem
// with diagonal information, solved by its multiplicative algorithm (λᵢ ← λᵢ·gᵢ, renormalized).
// The λ-weighted mean of g is 1, and at the optimum its maximum is 1 too; stopped where the
// maximum is 1 + ε, u/max g holds every point and the duality gap, m·log max g, bounds the
// volume within (1 + ε)^{m/2} of the least. The thesis fitted the axes by brute-force search.
Impostor fit_ellipsoid(std::span<const glm::vec3> points, const glm::vec3& center) {
  constexpr double kEpsilon = 1e-5;
  constexpr int kMaxIterations = 100000;
  std::vector<glm::dvec3> s(points.size());
  glm::dvec3 span(0.0);
  for (size_t i = 0; i < points.size(); ++i) {
    const glm::dvec3 d = glm::dvec3(points[i]) - glm::dvec3(center);
    if (!std::isfinite(d.x) || !std::isfinite(d.y) || !std::isfinite(d.z))
      throw bad_input("point {} of an impostor fit is not finite", i);
    s[i] = d * d;
    span = glm::max(span, s[i]);
  }
  const glm::bvec3 spanned(span.x > 0.0, span.y > 0.0, span.z > 0.0);
  const int m = int(spanned.x) + int(spanned.y) + int(spanned.z);
  Impostor out{.shape = ImpostorShape::Ellipsoid, .center = center, .half_extent = glm::vec3(0.0f), .origin = center};
  if (m == 0) return out;

  std::vector<double> lambda(s.size(), double(m) / double(s.size())), gain(s.size());
  glm::dvec3 u(0.0);
  for (int iteration = 0;; ++iteration) {
    glm::dvec3 information(0.0);
    for (size_t i = 0; i < s.size(); ++i) information += lambda[i] * s[i];
    for (int k = 0; k < 3; ++k) u[k] = spanned[k] ? 1.0 / information[k] : 0.0;  // an unspanned axis adds 0
    double worst = 0.0;
    for (size_t i = 0; i < s.size(); ++i) worst = std::max(worst, gain[i] = glm::dot(s[i], u));
    if (worst <= 1.0 + kEpsilon || iteration == kMaxIterations) {
      u /= worst;  // every point inside, the farthest on the surface
      break;
    }
    double total = 0.0;
    for (size_t i = 0; i < s.size(); ++i) total += lambda[i] *= gain[i];
    for (double& l : lambda) l *= m / total;
  }
  for (int k = 0; k < 3; ++k) out.half_extent[k] = spanned[k] ? float(1.0 / std::sqrt(u[k])) : 0.0f;
  return out;
}

Impostor fit_box(std::span<const glm::vec3> points, const glm::vec3& origin) {
  if (points.empty()) throw bad_input("a box impostor around no point");
  glm::vec3 lo = points.front(), hi = points.front();
  for (const glm::vec3& p : points) lo = glm::min(lo, p), hi = glm::max(hi, p);
  return {.shape = ImpostorShape::Box, .center = 0.5f * (lo + hi), .half_extent = 0.5f * (hi - lo), .origin = origin};
}

Impostor fit_sphere(std::span<const glm::vec3> points, const glm::vec3& center) {
  if (points.empty()) throw bad_input("a sphere impostor around no point");
  float radius = 0.0f;
  for (const glm::vec3& p : points) radius = std::max(radius, glm::length(p - center));
  return {.shape = ImpostorShape::Sphere, .center = center, .half_extent = glm::vec3(radius), .origin = center};
}

std::vector<uint8_t> convex_hull_triangles(std::span<const glm::vec3> positions, std::span<const uint32_t> indices) {
  std::vector<uint8_t> on_hull(indices.size() / 3, 0);
  if (positions.empty()) return on_hull;
  glm::dvec3 lo(positions.front()), hi(positions.front());
  for (const glm::vec3& p : positions) lo = glm::min(lo, glm::dvec3(p)), hi = glm::max(hi, glm::dvec3(p));
  const double tolerance = 1e-5 * glm::length(hi - lo);
  for (size_t t = 0; t < on_hull.size(); ++t) {
    const uint32_t i0 = indices[3 * t], i1 = indices[3 * t + 1], i2 = indices[3 * t + 2];
    if (std::max({i0, i1, i2}) >= positions.size())
      throw bad_input("triangle {} names a vertex beyond the mesh's {}", t, positions.size());
    const glm::dvec3 a(positions[i0]), b(positions[i1]), c(positions[i2]);
    const glm::dvec3 n = glm::cross(b - a, c - a);
    const double length = glm::length(n);
    if (!(length > 0.0)) continue;
    const glm::dvec3 unit = n / length;
    // Which side is outside is the side no vertex is on: either orientation of the winding works.
    double above = 0.0, below = 0.0;
    for (const glm::vec3& p : positions) {
      const double d = glm::dot(glm::dvec3(p) - a, unit);
      above = std::max(above, d), below = std::min(below, d);
    }
    on_hull[t] = above <= tolerance || below >= -tolerance;
  }
  return on_hull;
}

}  // namespace rayfold
