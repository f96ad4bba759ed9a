// Sampling glTF animations: keyframe search and STEP / LINEAR / CUBICSPLINE interpolation
// (glTF 2.0 specification, appendix C), with spherical interpolation for LINEAR rotations.

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "engine/core/error.h"
#include "engine/scene/scene.h"

namespace rayfold {
namespace {

// Shortest-arc spherical interpolation of unit quaternions stored as (x, y, z, w).
glm::vec4 slerp(glm::vec4 a, glm::vec4 b, float s) {
  float cos_theta = glm::dot(a, b);
  if (cos_theta < 0.0f) {  // q and −q are the same rotation; take the shorter way round
    b = -b;
    cos_theta = -cos_theta;
  }
  // Nearly parallel: sin θ → 0 makes the slerp weights ill-conditioned, and nlerp is exact enough.
  if (cos_theta > 0.9995f) return glm::normalize(a + s * (b - a));
  const float theta = std::acos(cos_theta);
  const float sin_theta = std::sin(theta);
  return (std::sin((1.0f - s) * theta) / sin_theta) * a + (std::sin(s * theta) / sin_theta) * b;
}

glm::vec4 sample_channel(const AnimationChannel& channel, float t) {
  const std::vector<float>& times = channel.times;
  const size_t n = times.size();
  const bool cubic = channel.interpolation == Interpolation::CubicSpline;
  const bool rotation = channel.path == AnimatedPath::Rotation;
  // CubicSpline keys are (in-tangent, value, out-tangent) triples.
  auto value = [&](size_t k) { return cubic ? channel.values[3 * k + 1] : channel.values[k]; };
  auto finish = [&](glm::vec4 v) { return rotation ? glm::normalize(v) : v; };

  if (t <= times.front()) return finish(value(0));
  if (t >= times.back()) return finish(value(n - 1));
  // The segment [times[k], times[k+1]) holding t; load_gltf guarantees increasing times.
  const size_t k = static_cast<size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin()) - 1;
  const float dt = times[k + 1] - times[k];
  const float s = (t - times[k]) / dt;

  switch (channel.interpolation) {
    case Interpolation::Step: return finish(value(k));
    case Interpolation::Linear:
      return rotation ? slerp(value(k), value(k + 1), s) : value(k) + s * (value(k + 1) - value(k));
    case Interpolation::CubicSpline: {
      // Hermite basis; tangents are stored per unit time, so they scale with the segment length.
      const glm::vec4 p0 = value(k);
      const glm::vec4 m0 = dt * channel.values[3 * k + 2];  // out-tangent of key k
      const glm::vec4 p1 = value(k + 1);
      const glm::vec4 m1 = dt * channel.values[3 * (k + 1) + 0];  // in-tangent of key k+1
      const float s2 = s * s, s3 = s2 * s;
      return finish((2.0f * s3 - 3.0f * s2 + 1.0f) * p0 + (s3 - 2.0f * s2 + s) * m0 + (-2.0f * s3 + 3.0f * s2) * p1 +
                    (s3 - s2) * m1);
    }
  }
  return finish(value(k));
}

std::string animation_names(const std::vector<Animation>& animations) {
  if (animations.empty()) return "none";
  std::string names;
  for (const Animation& a : animations) names += (names.empty() ? "" : ", ") + a.name;
  return names;
}

}  // namespace

const Animation& Scene::animation(const std::string& name) const {
  for (const Animation& a : animations)
    if (a.name == name) return a;
  throw bad_input("unknown animation '{}' (the scene has: {})", name, animation_names(animations));
}

void Scene::apply_animation(const std::string& name, float time) {
  const Animation& anim = animation(name);
  const float t = std::clamp(time, anim.start_time, anim.end_time);
  for (const AnimationChannel& channel : anim.channels) {
    if (channel.times.empty()) continue;
    const glm::vec4 v = sample_channel(channel, t);
    Node& node = nodes[static_cast<size_t>(channel.node)];
    // An animated value is TRS; it replaces a fixed matrix a parameter dimension may have set.
    node.matrix.reset();
    switch (channel.path) {
      case AnimatedPath::Translation: node.translation = glm::vec3(v); break;
      case AnimatedPath::Rotation: node.rotation = glm::quat(v.w, v.x, v.y, v.z); break;
      case AnimatedPath::Scale: node.scale = glm::vec3(v); break;
    }
  }
  update_world_transforms();
}

}  // namespace rayfold
