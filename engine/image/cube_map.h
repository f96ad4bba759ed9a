#pragma once
// Cube-map face geometry in Vulkan's conventions (the specification's cube map face selection):
// faces +X, −X, +Y, −Y, +Z, −Z in that order, and a face's (s, t) from its (sc, tc, ma) axes.
// Face coordinates (a, b) = (sc/|ma|, tc/|ma|) run over [-1, 1]², so the cube is [-1, 1]³.
// Seamless filtering treats the faces across an edge as if unfolded into the face's plane;
// these functions give that correspondence to capture's probe neighbourhoods, the pyramidal
// term's prolongation and the codec's decimation.

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "engine/image/image.h"

namespace rayfold {

inline constexpr uint32_t kCubeFaces = 6;

glm::dvec3 cube_face_normal(uint32_t face);
// The point of the cube's surface (or of the face's plane, for |a| or |b| > 1) at face
// coordinates (a, b).
glm::dvec3 cube_face_point(uint32_t face, double a, double b);
// The face coordinates of a point in the face's plane: the inverse of cube_face_point.
glm::dvec2 cube_face_coordinates(uint32_t face, const glm::dvec3& point);
// The face whose cone holds `direction` (not zero), as the sampler selects it.
uint32_t cube_face_of(const glm::dvec3& direction);

// A texel index of a face `size` texels wide, possibly one or more texels past one edge (not
// past two: a corner), carried onto the adjacent face as seamless filtering reads it; indices
// inside the face, and corners, stay on the face (a corner clamped to it).
struct CubeTexel {
  uint32_t face, x, y;
};
CubeTexel cube_texel(uint32_t face, uint32_t size, int64_t x, int64_t y);

// A cube map with its whole MIP chain in one file, as OpenEXR keeps cube maps: each level one
// image with the six faces stacked top to bottom in the order above (s × 6s; row f·s + y is row
// y of face f), so a level's pixels in row order are its texels in TexelLayout::cube_chain order.
// The file is a tiled MIP-mapped EXR (exr_mipmap.h) whose chain continues past the 1 × 6 level
// to 1 × 3 and 1 × 1, averages that readers drop.
struct CubeMapExr {
  std::vector<Image> levels;                      // level l: s_l × 6·s_l, s_l = size >> l, down to 1 × 6
  std::map<std::string, std::string> attributes;  // as MipmapExr's
  uint32_t size() const { return levels.empty() ? 0 : uint32_t(levels[0].width()); }
};
void write_cube_map_exr(const std::filesystem::path& path, const CubeMapExr& map, bool write_alpha = false);
// Bad input naming the file for anything read_mipmap_exr refuses, and for a chain that is not a
// cube's (a level-0 height other than six widths, a width that is not a power of two).
CubeMapExr read_cube_map_exr(const std::filesystem::path& path);

}  // namespace rayfold
