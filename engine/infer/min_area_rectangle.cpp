#include "engine/infer/min_area_rectangle.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace rayfold {
namespace {

double cross(glm::dvec2 o, glm::dvec2 a, glm::dvec2 b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); }

OrientedRectangle bounds_along(std::span<const glm::dvec2> points, double angle) {
  const glm::dvec2 e1(std::cos(angle), std::sin(angle)), e2(-e1.y, e1.x);
  OrientedRectangle r{.angle = angle, .min = glm::dvec2(INFINITY), .max = glm::dvec2(-INFINITY)};
  for (const glm::dvec2& p : points) {
    const glm::dvec2 q(e1.x * p.x + e1.y * p.y, e2.x * p.x + e2.y * p.y);
    r.min = glm::min(r.min, q);
    r.max = glm::max(r.max, q);
  }
  return r;
}

}  // namespace

std::vector<glm::dvec2> convex_hull(std::span<const glm::dvec2> points) {
  // Andrew's monotone chain.
  std::vector<glm::dvec2> p(points.begin(), points.end());
  std::sort(p.begin(), p.end(), [](glm::dvec2 a, glm::dvec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  std::vector<glm::dvec2> hull(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  for (size_t i = p.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(hull[k - 2], hull[k - 1], p[i]) <= 0) --k;
    hull[k++] = p[i];
  }
  hull.resize(k - 1);
  return hull;
}

OrientedRectangle min_area_rectangle(std::span<const glm::dvec2> points) {
  const std::vector<glm::dvec2> hull = convex_hull(points);
  if (hull.empty()) return {};
  constexpr double quarter_turn = 0.5 * std::numbers::pi;
  OrientedRectangle best = bounds_along(hull, 0.0);
  for (size_t i = 0; i < hull.size() && hull.size() >= 3; ++i) {
    const glm::dvec2 edge = hull[(i + 1) % hull.size()] - hull[i];
    // A rectangle's orientation repeats every quarter turn: the smallest turn represents it, so
    // an edge at 90° − ε means a turn by −ε, not a swap of the axes.
    double angle = std::remainder(std::atan2(edge.y, edge.x), quarter_turn);
    if (angle <= -0.5 * quarter_turn) angle += quarter_turn;
    const OrientedRectangle candidate = bounds_along(hull, angle);
    const double tolerance = 1e-9 * std::max(best.area(), 1e-300);
    if (candidate.area() < best.area() - tolerance ||
        (candidate.area() <= best.area() + tolerance && std::abs(candidate.angle) < std::abs(best.angle)))
      best = candidate;
  }
  return best;
}

}  // namespace rayfold
