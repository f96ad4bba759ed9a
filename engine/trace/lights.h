#pragma once
// Every light of the posed scene, for next-event estimation and for weighting the emitters a
// BSDF-sampled ray happens to hit (multiple importance sampling):
//   point / spot   glTF intensity × colour as radiant intensity I (W/sr in our units), glTF's
//                  range window and spot cone falloff;
//   directional    glTF illuminance × colour as irradiance from the light's direction;
//   spherical      a point light with sphere_radius r > 0: a sphere of uniform radiance
//                  I/(π r²), so its intensity in every direction (and its power) is the point
//                  light's; sampled by the cone it subtends; not Embree geometry, found by an
//                  analytic ray–sphere test; the range window is not applied;
//   emissive mesh  every triangle of an emissive material, radiance emissive × texture, from
//                  both faces; sampled uniformly by area.
// One light is chosen per sample in proportion to its power. Without `sample_emissive_meshes`
// the emissive triangles are not sampled (found by BSDF samples alone, for comparison).

#include <optional>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "engine/scene/scene.h"
#include "engine/trace/embree_scene.h"
#include "engine/trace/sampling.h"
#include "engine/trace/texture.h"

namespace rayfold {

struct LightSample {
  glm::vec3 radiance{0.0f};   // arriving radiance; for point lights I·window/d², directional E
  glm::vec3 direction{0.0f};  // unit, from the shading point toward the light
  glm::vec3 target{0.0f};     // the sampled point, for the shadow ray (unused when directional)
  float pdf = 0.0f;           // solid-angle density × selection probability; selection probability alone for delta
  bool delta = false;         // a point, spot or directional light: no BSDF sample can hit it
  bool infinite = false;      // directional: the shadow ray runs to infinity
};

struct SphereLightHit {
  int light = -1;  // index among the sphere lights
  float t = 0.0f;
};

class LightSet {
 public:
  LightSet(const Scene& scene, const EmbreeScene& geometry, const TextureSet& textures,
           bool sample_emissive_meshes = true);

  bool empty() const { return distribution_.empty(); }

  // One light sample as seen from `point`; nullopt when the chosen light cannot reach it.
  std::optional<LightSample> sample(glm::vec3 point, float u_select, glm::vec2 u) const;

  // The nearest sphere light along the ray with t in (ray.tnear, t_max), hit from outside.
  std::optional<SphereLightHit> intersect_spheres(const Ray& ray, float t_max) const;
  // Radiance leaving sphere light `light` toward `viewer`, and the density sample() would have
  // given that direction from there.
  glm::vec3 sphere_radiance(int light, glm::vec3 viewer) const;
  float sphere_pdf(int light, glm::vec3 viewer) const;

  // Emitted radiance of a surface point (0 unless its material is emissive) and the density
  // sample() gives its direction as seen from `viewer`.
  glm::vec3 emitted(const SurfacePoint& point) const;
  float emitter_pdf(const SurfacePoint& point, glm::vec3 viewer) const;
  bool samples_emissive_meshes() const { return sample_emissive_meshes_; }

 private:
  struct Punctual {
    LightType type;
    glm::vec3 position;
    glm::vec3 direction;  // where the light points (spot, directional)
    glm::vec3 intensity;  // radiant intensity (point/spot/sphere) or irradiance (directional)
    float range;
    float cos_inner, cos_outer;
    float radius;  // > 0: spherical
  };
  struct EmissiveObject {
    glm::vec3 factor;
    int texture;
    size_t first_light;  // distribution index of triangle 0
  };

  glm::vec3 punctual_falloff(const Punctual& light, glm::vec3 to_point, float distance) const;
  std::optional<LightSample> sample_punctual(const Punctual& light, glm::vec3 point, glm::vec2 u) const;
  std::optional<LightSample> sample_triangle(int object, int triangle, glm::vec3 point, glm::vec2 u) const;

  const EmbreeScene& geometry_;
  const TextureSet& textures_;
  std::vector<Punctual> punctual_;       // distribution indices [0, punctual_.size())
  std::vector<int> sphere_lights_;       // indices into punctual_ of the spherical ones
  std::vector<int> emissive_of_object_;  // per object: index into emissive_, or -1
  std::vector<EmissiveObject> emissive_;
  std::vector<std::pair<int, int>> triangles_;  // distribution index − punctual count → (object, triangle)
  DiscreteDistribution distribution_;
  bool sample_emissive_meshes_ = true;
};

}  // namespace rayfold
