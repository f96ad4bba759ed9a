#pragma once
// The smallest-area rectangle around a set of 2D points (thesis 3.2, step 5): a chart is rotated
// so this rectangle is axis-aligned, which is what makes the texture no larger than it must be.
// The minimum is exact: some side of it lies along an edge of the points' convex hull, so the
// hull's edge directions are the only ones searched.

#include <span>
#include <vector>

#include <glm/common.hpp>
#include <glm/vec2.hpp>

namespace rayfold {

// Counter-clockwise, no repeated or collinear points; fewer than three points come back as given
// (deduplicated).
std::vector<glm::dvec2> convex_hull(std::span<const glm::dvec2> points);

struct OrientedRectangle {
  // The rectangle's first axis is (cos angle, sin angle), the second (-sin, cos); angle ∈ (−π/4, π/4],
  // the smallest turn that makes it axis-aligned.
  double angle = 0.0;
  // Extents of the points' projections onto the two axes.
  glm::dvec2 min{0.0};
  glm::dvec2 max{0.0};

  glm::dvec2 size() const { return max - min; }
  double area() const { return (max.x - min.x) * (max.y - min.y); }
};

// Among rectangles of equal area (to 1e-9 relative) the one closest to axis-aligned is chosen, so
// an axis-aligned chart is never turned by rounding noise.
OrientedRectangle min_area_rectangle(std::span<const glm::dvec2> points);

}  // namespace rayfold
