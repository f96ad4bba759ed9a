#pragma once
// Environment-map impostors (thesis 5.4 and 5.7): the simple geometry a reflected ray is
// intersected with to index a cube map. The hit point minus the map's origin is the cube-map
// vector, so a reflection moves with the viewpoint as the reflected geometry would, where a map
// at infinity (the hardware's own) would not. The local layer of a reflector uses the least
// axis-aligned ellipsoid about its centroid that holds it; the distant layer a box or a sphere
// around the scene.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/scene/scene.h"

namespace rayfold {

enum class ImpostorShape { Box, Sphere, Ellipsoid };

struct Impostor {
  ImpostorShape shape = ImpostorShape::Box;
  glm::vec3 center{0.0f};
  glm::vec3 half_extent{1.0f};  // the box's half sizes, the ellipsoid's semi-axes, the sphere's radius thrice
  glm::vec3 origin{0.0f};       // the cube map's origin: its lookup vector is hit − origin

  float volume() const;
  // Where the ray from `from` along `direction` (any length but zero) leaves the impostor, for
  // a start inside it (a reflector's vertex inside its own maps' impostors); none when the ray
  // never reaches the surface ahead of it.
  std::optional<glm::vec3> exit_point(const glm::vec3& from, const glm::vec3& direction) const;
};

// The area-weighted average of a mesh's triangle centroids (thesis 5.4), in the positions'
// space: a reflector's map origin. The vertices' mean when every triangle is degenerate.
glm::vec3 area_weighted_centroid(std::span<const glm::vec3> positions, std::span<const uint32_t> indices);

// The axis-aligned ellipsoid centred at `center` of least volume that holds every point (the
// local layer's impostor, thesis 5.7). Its semi-axes solve a convex problem in their inverse
// squares; see the .cpp. A point at the centre alone, or no point, gives a degenerate
// ellipsoid of zero semi-axes along the directions no point spans.
Impostor fit_ellipsoid(std::span<const glm::vec3> points, const glm::vec3& center);

// The axis-aligned box of the points (a room's distant layer), and the sphere about `center`
// through the farthest point; both with `origin` as the map origin.
Impostor fit_box(std::span<const glm::vec3> points, const glm::vec3& origin);
Impostor fit_sphere(std::span<const glm::vec3> points, const glm::vec3& center);

// Per triangle, whether it lies on the mesh's convex hull: no vertex of the mesh is in front of
// its plane by more than 10⁻⁵ of the mesh's extent. A ray reflected off such a triangle leaves
// the mesh's hull at once and cannot meet the mesh again, so with a local layer of the reflector
// alone those triangles draw the distant map only (thesis 5.7). Degenerate triangles count as
// off the hull.
std::vector<uint8_t> convex_hull_triangles(std::span<const glm::vec3> positions, std::span<const uint32_t> indices);

}  // namespace rayfold
