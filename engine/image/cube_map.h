#pragma once
// Cube-map face geometry in Vulkan's conventions (the specification's cube map face selection):
// faces +X, −X, +Y, −Y, +Z, −Z in that order, and a face's (s, t) from its (sc, tc, ma) axes.
// Face coordinates (a, b) = (sc/|ma|, tc/|ma|) run over [-1, 1]², so the cube is [-1, 1]³.
// Seamless filtering treats the faces across an edge as if unfolded into the face's plane;
// these functions give that correspondence to capture's probe neighbourhoods, the pyramidal
// term's prolongation and the codec's decimation.

#include <cstdint>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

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

}  // namespace rayfold
