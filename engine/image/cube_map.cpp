#include "engine/image/cube_map.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace rayfold {

glm::dvec3 cube_face_normal(uint32_t face) {
  glm::dvec3 n(0.0);
  n[face / 2] = face % 2 == 0 ? 1.0 : -1.0;
  return n;
}

glm::dvec3 cube_face_point(uint32_t face, double a, double b) {
  switch (face) {
    case 0: return {1.0, -b, -a};
    case 1: return {-1.0, -b, a};
    case 2: return {a, 1.0, b};
    case 3: return {a, -1.0, -b};
    case 4: return {a, -b, 1.0};
    default: return {-a, -b, -1.0};
  }
}

glm::dvec2 cube_face_coordinates(uint32_t face, const glm::dvec3& p) {
  switch (face) {
    case 0: return {-p.z, -p.y};
    case 1: return {p.z, -p.y};
    case 2: return {p.x, p.z};
    case 3: return {p.x, -p.z};
    case 4: return {p.x, -p.y};
    default: return {-p.x, -p.y};
  }
}

uint32_t cube_face_of(const glm::dvec3& d) {
  const glm::dvec3 m = glm::abs(d);
  // Vulkan breaks ties toward z, then y (the specification leaves them to the implementation;
  // the callers here never sit on a tie).
  if (m.z >= m.x && m.z >= m.y) return d.z >= 0.0 ? 4u : 5u;
  if (m.y >= m.x) return d.y >= 0.0 ? 2u : 3u;
  return d.x >= 0.0 ? 0u : 1u;
}

CubeTexel cube_texel(uint32_t face, uint32_t size, int64_t x, int64_t y) {
  const int64_t n = size;
  const bool out_x = x < 0 || x >= n, out_y = y < 0 || y >= n;
  if (!out_x && !out_y) return {face, uint32_t(x), uint32_t(y)};
  if (out_x && out_y)
    return {face, uint32_t(std::clamp<int64_t>(x, 0, n - 1)), uint32_t(std::clamp<int64_t>(y, 0, n - 1))};
  // The texel's centre in the face's plane lies beyond one edge by `beyond` face units; folding
  // the plane about that edge onto the adjacent face puts it as far inside that face.
  const double a = (double(x) + 0.5) / double(n) * 2.0 - 1.0, b = (double(y) + 0.5) / double(n) * 2.0 - 1.0;
  const glm::dvec3 p = cube_face_point(face, a, b);
  const glm::dvec3 off = p * (glm::dvec3(1.0) - glm::abs(cube_face_normal(face)));
  const int axis = std::abs(off.x) >= std::abs(off.y) && std::abs(off.x) >= std::abs(off.z) ? 0
                   : std::abs(off.y) >= std::abs(off.z)                                     ? 1
                                                                                            : 2;
  const uint32_t neighbour = uint32_t(2 * axis + (off[axis] > 0.0 ? 0 : 1));
  const double beyond = std::abs(off[axis]) - 1.0;
  const glm::dvec3 folded = p - beyond * (cube_face_normal(face) + cube_face_normal(neighbour));
  const glm::dvec2 c = cube_face_coordinates(neighbour, folded);
  const auto index = [&](double v) {
    return uint32_t(std::clamp<int64_t>(int64_t(std::floor((v + 1.0) * 0.5 * double(n))), 0, n - 1));
  };
  return {neighbour, index(c.x), index(c.y)};
}

}  // namespace rayfold
