#include "engine/image/cube_map.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include <glm/geometric.hpp>

#include "engine/core/error.h"
#include "engine/image/exr_mipmap.h"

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

void write_cube_map_exr(const std::filesystem::path& path, const CubeMapExr& map, bool write_alpha) {
  const uint32_t size = map.size();
  if (size == 0 || !std::has_single_bit(size) || map.levels.size() != uint32_t(std::countr_zero(size)) + 1)
    throw internal_error("a cube map of {} levels at face size {}", map.levels.size(), size);
  MipmapExr file;
  file.attributes = map.attributes;
  file.attributes["cube_faces"] = std::to_string(kCubeFaces);
  file.levels = map.levels;
  for (size_t l = 0; l < map.levels.size(); ++l)
    if (map.levels[l].width() != int(size >> l) || map.levels[l].height() != int(kCubeFaces * (size >> l)))
      throw internal_error("cube map level {} is {}x{}", l, map.levels[l].width(), map.levels[l].height());
  // OpenEXR's chain goes on to 1×1: 1×3 and 1×1, each the mean of the rows above it.
  for (int height = int(kCubeFaces) / 2; height >= 1; height /= 2) {
    const Image& above = file.levels.back();
    Image level(1, height);
    const int rows = above.height() / height;
    for (int y = 0; y < height; ++y) {
      glm::vec4 sum(0.0f);
      for (int k = 0; k < rows; ++k) sum += above.at(0, y * rows + k);
      level.at(0, y) = sum / float(rows);
    }
    file.levels.push_back(std::move(level));
  }
  write_mipmap_exr(path, file, write_alpha);
}

CubeMapExr read_cube_map_exr(const std::filesystem::path& path) {
  MipmapExr file = read_mipmap_exr(path);
  const int size = file.levels.empty() ? 0 : file.levels[0].width();
  if (size <= 0 || !std::has_single_bit(uint32_t(size)) || file.levels[0].height() != int(kCubeFaces) * size)
    throw bad_input("not a cube map: level 0 is {}x{}, not s x 6s with s a power of two",
                    file.levels.empty() ? 0 : file.levels[0].width(), file.levels.empty() ? 0 : file.levels[0].height())
        .in_file(path.string());
  CubeMapExr map;
  map.attributes = std::move(file.attributes);
  map.attributes.erase("cube_faces");
  file.levels.resize(size_t(std::countr_zero(uint32_t(size))) + 1);
  map.levels = std::move(file.levels);
  return map;
}

}  // namespace rayfold
