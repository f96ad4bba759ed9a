#include "tests/support/test_meshes.h"

#include <cmath>
#include <numbers>

namespace rayfold::test {

Mesh cylinder_mesh(int segments, int rings) {
  Mesh m;
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i <= segments; ++i) {
      const double t = 2 * std::numbers::pi * i / segments;
      m.positions.push_back({float(0.5 * std::cos(t)), float(double(j) / rings - 0.5), float(0.5 * std::sin(t))});
      m.normals.push_back({float(std::cos(t)), 0, float(std::sin(t))});
      m.uvs.push_back({float(i) / segments, float(j) / rings});
    }
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i) {
      const uint32_t a = j * (segments + 1) + i, b = a + 1, c = a + segments + 1, d = c + 1;
      m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
    }
  return m;
}

}  // namespace rayfold::test
