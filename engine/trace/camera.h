#pragma once
// The glTF perspective camera as a ray generator, and where a pixel's camera samples land.
// The renderer and the benchmark's bare intersection loop share both, so they trace the same
// primary rays.

#include <cstdint>

#include <glm/mat3x3.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "engine/image/pixel_filter.h"
#include "engine/scene/scene.h"
#include "engine/trace/embree_scene.h"

namespace rayfold {

// A pinhole through Scene::view_matrix with the same field of view and aspect rule as
// Scene::projection_matrix, so the traced image lines up with the rasterized one. Rays start at
// the near plane and stop at the far plane, as the rasterizer clips.
class PinholeCamera {
 public:
  PinholeCamera(const Scene& scene, const Camera& camera, int width, int height);

  // film: position in pixels from the image's top-left corner (pixel centres at +0.5).
  Ray ray(glm::vec2 film) const;

 private:
  glm::mat3 camera_to_world_;
  glm::vec3 origin_;
  glm::vec2 inverse_size_;
  float tan_half_x_, tan_half_y_;
  float znear_, zfar_;
};

// Where a camera sample of pixel (x, y) lands on the film: the point (u.x, u.y) of the unit
// square (the sample's group 0, sampling.h) moved by the pixel filter's inverse CDF, so the plain
// average of a pixel's samples is its filtered value.
glm::vec2 film_position(const PixelFilter& filter, int x, int y, glm::vec4 u);

}  // namespace rayfold
