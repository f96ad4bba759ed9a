#include "assets/demo_meshes.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "engine/core/error.h"

namespace rayfold::demo {

void MeshData::append(const MeshData& other) {
  const auto base = static_cast<uint32_t>(positions.size());
  positions.insert(positions.end(), other.positions.begin(), other.positions.end());
  normals.insert(normals.end(), other.normals.begin(), other.normals.end());
  uvs.insert(uvs.end(), other.uvs.begin(), other.uvs.end());
  for (uint32_t index : other.indices) indices.push_back(base + index);
}

MeshData make_plane(glm::vec3 origin, glm::vec3 edge_s, glm::vec3 edge_t, int cells_s, int cells_t, const UvPatch& uv) {
  if (cells_s < 1 || cells_t < 1) throw internal_error("make_plane: {}×{} cells", cells_s, cells_t);
  MeshData mesh;
  const glm::vec3 normal = glm::normalize(glm::cross(edge_s, edge_t));
  for (int j = 0; j <= cells_t; ++j) {
    for (int i = 0; i <= cells_s; ++i) {
      const float s = float(i) / float(cells_s);
      const float t = float(j) / float(cells_t);
      mesh.positions.push_back(origin + s * edge_s + t * edge_t);
      mesh.normals.push_back(normal);
      mesh.uvs.push_back(uv.at(s, t));
    }
  }
  // Walking +s then +t turns counter-clockwise about cross(edge_s, edge_t), glTF's front face.
  const auto row = static_cast<uint32_t>(cells_s + 1);
  for (int j = 0; j < cells_t; ++j) {
    for (int i = 0; i < cells_s; ++i) {
      const uint32_t a = uint32_t(j) * row + uint32_t(i);
      const uint32_t b = a + 1, c = a + row + 1, d = a + row;
      mesh.indices.insert(mesh.indices.end(), {a, b, c, a, c, d});
    }
  }
  return mesh;
}

MeshData make_box(glm::vec3 size, float max_edge) {
  const glm::vec3 h = 0.5f * size;
  const float X = size.x, Y = size.y, Z = size.z;

  // The cross in image coordinates (a to the right, b down), before scaling into [0,1]².
  const float layout_w = 2.0f * (X + Z), layout_h = 2.0f * Z + Y;
  // Filling the square on each axis separately gives a slab's faces far more texels than a
  // uniform fit would; the stretch is one affine map, which the chart stage undoes anyway.
  const float margin = 1.0f / 128.0f;
  const glm::vec2 scale = glm::vec2(1.0f - 2.0f * margin) / glm::vec2(layout_w, layout_h);

  struct Face {
    glm::vec3 normal, right, up;  // as seen from outside, with `up` toward the image's top
    float width, height;          // metres along right and up
    float a0, b0;                 // top-left corner of the face in the layout
  };
  const glm::vec3 px{1, 0, 0}, py{0, 1, 0}, pz{0, 0, 1};
  // Neighbours in the layout share an edge on the box, so texture seams only run where the
  // cross is cut open.
  const Face faces[] = {
      {-px, pz, py, Z, Y, 0.0f, Z},        // -X: its right edge meets +Z
      {pz, px, py, X, Y, Z, Z},            // +Z, the centre of the cross
      {px, -pz, py, Z, Y, Z + X, Z},       // +X
      {-pz, -px, py, X, Y, 2 * Z + X, Z},  // -Z
      {py, px, -pz, X, Z, Z, 0.0f},        // +Y, folded up from the top edge of +Z
      {-py, px, pz, X, Z, Z, Z + Y},       // -Y, folded down from the bottom edge of +Z
  };

  MeshData box;
  for (const Face& f : faces) {
    const float half_depth = std::abs(glm::dot(f.normal, h));
    const glm::vec3 origin = f.normal * half_depth - 0.5f * f.width * f.right - 0.5f * f.height * f.up;
    UvPatch uv;
    uv.origin = glm::vec2(margin) + scale * glm::vec2(f.a0, f.b0 + f.height);  // bottom-left
    uv.axis_s = {scale.x * f.width, 0.0f};
    uv.axis_t = {0.0f, -scale.y * f.height};  // up on the box is up in the image
    const int cells_s = std::max(1, int(std::ceil(f.width / max_edge)));
    const int cells_t = std::max(1, int(std::ceil(f.height / max_edge)));
    box.append(make_plane(origin, f.width * f.right, f.height * f.up, cells_s, cells_t, uv));
  }
  // Neighbouring faces compute their shared edge's vertices in different orders, so the floats
  // can differ in the last bit; snapping to micrometres makes the box watertight for rays.
  for (glm::vec3& p : box.positions) p = glm::round(p * 1e6f) / 1e6f;
  return box;
}

MeshData make_surface_of_revolution(std::span<const glm::vec2> profile, int segments, float crease_deg) {
  const size_t n = profile.size();
  if (n < 2 || segments < 3) {
    throw internal_error("surface of revolution: {} profile points, {} segments", n, segments);
  }

  // Arc length along the profile gives v, so texels keep their size along the meridian.
  std::vector<float> arc(n, 0.0f);
  for (size_t i = 1; i < n; ++i) arc[i] = arc[i - 1] + glm::length(profile[i] - profile[i - 1]);
  const float total = arc.back();
  if (!(total > 0.0f)) throw internal_error("surface of revolution: zero-length profile");

  // With the solid on the left of the direction of travel, the outward normal turns right.
  std::vector<glm::vec2> segment_normal(n - 1);
  for (size_t k = 0; k + 1 < n; ++k) {
    const glm::vec2 d = profile[k + 1] - profile[k];
    if (glm::length(d) <= 0.0f) throw internal_error("surface of revolution: repeated point {}", k);
    segment_normal[k] = glm::normalize(glm::vec2(d.y, -d.x));
  }

  MeshData mesh;
  const auto columns = static_cast<uint32_t>(segments + 1);  // the u = 0 seam is duplicated at u = 1
  const float cos_crease = std::cos(crease_deg * std::numbers::pi_v<float> / 180.0f);
  auto is_pole = [&](size_t i) { return profile[i].x <= 1e-7f; };
  for (size_t k = 0; k + 1 < n; ++k) {
    if (is_pole(k) && is_pole(k + 1)) throw internal_error("surface of revolution: segment {} on the axis", k);
  }

  // Emits one ring of vertices for profile point i with meridian normal n2 and returns its first
  // index. A pole still gets a vertex per column, at the column's centre in u, so each cap
  // triangle samples the texture above its own slice.
  auto emit_ring = [&](size_t i, glm::vec2 n2) {
    const auto first = static_cast<uint32_t>(mesh.positions.size());
    const bool pole = is_pole(i);
    const uint32_t count = pole ? uint32_t(segments) : columns;
    if (pole) n2 = glm::vec2(0.0f, n2.y >= 0.0f ? 1.0f : -1.0f);  // the exact normal on the axis
    for (uint32_t j = 0; j < count; ++j) {
      const float u = (float(j % uint32_t(segments)) + (pole ? 0.5f : 0.0f)) / float(segments);
      // The seam sits at -Z, facing away from the camera's side of the room.
      const float psi = 2.0f * std::numbers::pi_v<float> * u + std::numbers::pi_v<float>;
      const float radius = pole ? 0.0f : profile[i].x;
      const glm::vec3 radial{std::sin(psi), 0.0f, std::cos(psi)};
      mesh.positions.push_back(radius * radial + glm::vec3(0.0f, profile[i].y, 0.0f));
      mesh.normals.push_back(glm::normalize(n2.x * radial + glm::vec3(0.0f, n2.y, 0.0f)));
      mesh.uvs.push_back({pole ? u : float(j) / float(segments), 1.0f - arc[i] / total});
    }
    return first;
  };

  // Each profile point gets one ring shared by both neighbouring segments, or two where the
  // profile turns sharply enough that one averaged normal would smear the edge.
  std::vector<uint32_t> ring_below(n), ring_above(n);  // serving segment i-1 and segment i
  for (size_t i = 0; i < n; ++i) {
    if (i == 0) {
      ring_above[i] = emit_ring(i, segment_normal[0]);
    } else if (i + 1 == n) {
      ring_below[i] = emit_ring(i, segment_normal[n - 2]);
    } else if (glm::dot(segment_normal[i - 1], segment_normal[i]) < cos_crease) {
      ring_below[i] = emit_ring(i, segment_normal[i - 1]);
      ring_above[i] = emit_ring(i, segment_normal[i]);
    } else {
      ring_below[i] = ring_above[i] = emit_ring(i, glm::normalize(segment_normal[i - 1] + segment_normal[i]));
    }
  }

  // Quads between consecutive rings; next to a pole the quad collapses to one triangle whose
  // apex is the pole vertex of its own column.
  for (size_t k = 0; k + 1 < n; ++k) {
    const uint32_t a = ring_above[k], b = ring_below[k + 1];
    for (uint32_t j = 0; j < uint32_t(segments); ++j) {
      if (is_pole(k + 1)) {
        mesh.indices.insert(mesh.indices.end(), {a + j, a + j + 1, b + j});
      } else if (is_pole(k)) {
        mesh.indices.insert(mesh.indices.end(), {a + j, b + j + 1, b + j});
      } else {
        mesh.indices.insert(mesh.indices.end(), {a + j, a + j + 1, b + j + 1, a + j, b + j + 1, b + j});
      }
    }
  }
  return mesh;
}

std::vector<glm::vec2> sample_smooth_curve(std::span<const glm::vec2> knots, int per_span) {
  if (knots.size() < 2 || per_span < 1) throw internal_error("sample_smooth_curve: too few knots");
  // Mirrored end knots make the curve leave and arrive along its first and last chords.
  std::vector<glm::vec2> p;
  p.push_back(2.0f * knots[0] - knots[1]);
  p.insert(p.end(), knots.begin(), knots.end());
  p.push_back(2.0f * knots[knots.size() - 1] - knots[knots.size() - 2]);

  std::vector<glm::vec2> curve{knots[0]};
  for (size_t k = 1; k + 2 < p.size(); ++k) {
    // Centripetal knot spacing (alpha = 1/2) cannot overshoot into cusps or self-intersections.
    const glm::vec2 p0 = p[k - 1], p1 = p[k], p2 = p[k + 1], p3 = p[k + 2];
    const float t0 = 0.0f;
    const float t1 = t0 + std::sqrt(glm::length(p1 - p0));
    const float t2 = t1 + std::sqrt(glm::length(p2 - p1));
    const float t3 = t2 + std::sqrt(glm::length(p3 - p2));
    for (int s = 1; s <= per_span; ++s) {
      const float t = t1 + (t2 - t1) * float(s) / float(per_span);
      // Barry and Goldman's pyramid of linear interpolations.
      const glm::vec2 a1 = ((t1 - t) * p0 + (t - t0) * p1) / (t1 - t0);
      const glm::vec2 a2 = ((t2 - t) * p1 + (t - t1) * p2) / (t2 - t1);
      const glm::vec2 a3 = ((t3 - t) * p2 + (t - t2) * p3) / (t3 - t2);
      const glm::vec2 b1 = ((t2 - t) * a1 + (t - t0) * a2) / (t2 - t0);
      const glm::vec2 b2 = ((t3 - t) * a2 + (t - t1) * a3) / (t3 - t1);
      curve.push_back(((t2 - t) * b1 + (t - t1) * b2) / (t2 - t1));
    }
    curve.back() = p2;  // land exactly on the knot
  }
  return curve;
}

}  // namespace rayfold::demo
