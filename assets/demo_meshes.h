#pragma once
// Procedural mesh builders for the demo scene. Every mesh they produce carries what a Rayfold
// object needs: positions, unit normals, a non-overlapping TEXCOORD_0 layout inside [0,1]² (the
// object's texture domain) and a counter-clockwise triangle list, glTF's front-face convention.

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace rayfold::demo {

struct MeshData {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;
  std::vector<glm::vec2> uvs;  // glTF convention: v = 0 is the top row of the image
  std::vector<uint32_t> indices;

  size_t vertex_count() const { return positions.size(); }
  size_t triangle_count() const { return indices.size() / 3; }

  // Appends another mesh's vertices and triangles; the two keep their own UV regions.
  void append(const MeshData& other);
};

// Where a planar patch lands in texture space: the patch point at (s, t) ∈ [0,1]² gets
// uv = origin + s·axis_s + t·axis_t, so a patch may be placed, scaled or turned in the layout.
struct UvPatch {
  glm::vec2 origin{0.0f, 0.0f};
  glm::vec2 axis_s{1.0f, 0.0f};
  glm::vec2 axis_t{0.0f, 1.0f};

  glm::vec2 at(float s, float t) const { return origin + s * axis_s + t * axis_t; }
};

// A flat rectangle from `origin` spanned by `edge_s` and `edge_t`, split into cells_s × cells_t
// quads. It faces along cross(edge_s, edge_t).
MeshData make_plane(glm::vec3 origin, glm::vec3 edge_s, glm::vec3 edge_t, int cells_s, int cells_t, const UvPatch& uv);

// An axis-aligned box centred on the origin with flat-shaded faces no coarser than max_edge,
// unwrapped as a cross: the four sides in a row (-X, +Z, +X, -Z), +Y above the +Z face and -Y
// below it, scaled along u and v separately to fill [0,1]² (less a small margin).
MeshData make_box(glm::vec3 size, float max_edge);

// A closed solid of revolution about +Y. `profile` holds (radius, height) points, travelled so
// the solid lies on the left (e.g. bottom centre → outer rim → up → top centre); points on the
// axis become poles. Normals are smoothed between profile segments meeting at less than
// crease_deg and split otherwise. u = angle / 2π, v = 1 − (arc length along the profile) / total.
MeshData make_surface_of_revolution(std::span<const glm::vec2> profile, int segments, float crease_deg);

// Samples a centripetal Catmull-Rom spline through `knots` with `per_span` points per span,
// returning the curve from the first knot to the last (inclusive), for smooth lathe profiles.
std::vector<glm::vec2> sample_smooth_curve(std::span<const glm::vec2> knots, int per_span);

}  // namespace rayfold::demo
