#include "engine/trace/camera.h"

#include <cmath>
#include <limits>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "engine/core/error.h"
#include "engine/trace/sampling.h"

namespace rayfold {

PinholeCamera::PinholeCamera(const Scene& scene, const Camera& camera, int width, int height) {
  if (camera.node < 0 || static_cast<size_t>(camera.node) >= scene.nodes.size())
    throw bad_input("the camera has no node").for_object(camera.name);
  if (width < 1 || height < 1) throw bad_input("image size {}x{} is not positive", width, height);
  if (!(camera.yfov > 0.0f && camera.yfov < kPi))
    throw bad_input("camera yfov {} is out of range", camera.yfov).for_object(camera.name);
  const glm::mat4 camera_to_world = glm::inverse(scene.view_matrix(camera));
  camera_to_world_ = glm::mat3(camera_to_world);
  origin_ = glm::vec3(camera_to_world[3]);
  inverse_size_ = {1.0f / static_cast<float>(width), 1.0f / static_cast<float>(height)};
  const float aspect =
      camera.aspect_ratio > 0.0f ? camera.aspect_ratio : static_cast<float>(width) / static_cast<float>(height);
  tan_half_y_ = std::tan(0.5f * camera.yfov);
  tan_half_x_ = tan_half_y_ * aspect;
  znear_ = camera.znear;
  zfar_ = camera.zfar;
}

Ray PinholeCamera::ray(glm::vec2 film) const {
  const glm::vec2 ndc = 2.0f * film * inverse_size_ - glm::vec2(1.0f);
  // Camera space looks down -Z with +Y up; the image's first row is the top.
  const glm::vec3 to_plane = camera_to_world_ * glm::vec3(ndc.x * tan_half_x_, -ndc.y * tan_half_y_, -1.0f);
  const float length = glm::length(to_plane);
  Ray r;
  r.origin = origin_;
  r.direction = to_plane / length;
  // `to_plane` reaches camera-space depth 1, so depth z is at distance z·length.
  r.tnear = znear_ * length;
  r.tfar = zfar_ > 0.0f ? zfar_ * length : std::numeric_limits<float>::infinity();
  return r;
}

glm::vec2 film_position(const PixelFilter& filter, int x, int y, glm::vec4 u) {
  return glm::vec2(static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f) + filter.sample(glm::vec2(u.x, u.y));
}

}  // namespace rayfold
