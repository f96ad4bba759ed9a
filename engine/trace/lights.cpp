#include "engine/trace/lights.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "engine/core/error.h"
#include "engine/trace/bsdf.h"

namespace rayfold {
namespace {

// 1 − cos θmax of the cone a sphere of radius r subtends at distance d > r, without the
// cancellation of 1 − √(1 − r²/d²) for small, distant spheres.
float sphere_cone_one_minus_cos(float radius, float distance) {
  const float sin2 = std::min(1.0f, (radius * radius) / (distance * distance));
  return sin2 / (1.0f + std::sqrt(1.0f - sin2));
}

}  // namespace

LightSet::LightSet(const Scene& scene, const EmbreeScene& geometry, const TextureSet& textures,
                   bool sample_emissive_meshes)
    : geometry_(geometry), textures_(textures), sample_emissive_meshes_(sample_emissive_meshes) {
  std::vector<double> weights;
  const float scene_radius = geometry.bounds_radius() > 0.0f ? geometry.bounds_radius() : 1.0f;
  for (const Light& light : scene.lights) {
    if (light.node < 0 || static_cast<size_t>(light.node) >= scene.nodes.size())
      throw bad_input("the light has no node").for_object(light.name);
    Punctual p;
    p.type = light.type;
    p.position = scene.light_position(light);
    p.direction = scene.light_direction(light);
    p.intensity = light.color * light.intensity;
    p.range = light.range;
    p.cos_inner = std::cos(light.inner_cone);
    p.cos_outer = std::cos(light.outer_cone);
    p.radius = light.type == LightType::Directional ? 0.0f : light.sphere_radius;
    const double strength = std::max(0.0f, luminance(p.intensity));
    double power = 0.0;
    switch (p.type) {
      case LightType::Point: power = 4.0 * kPi * strength; break;
      case LightType::Spot: power = 2.0 * kPi * (1.0 - 0.5 * (p.cos_inner + p.cos_outer)) * strength; break;
      // The power a directional light delivers into the scene's bounding sphere.
      case LightType::Directional: power = kPi * scene_radius * scene_radius * strength; break;
    }
    if (p.radius > 0.0f) sphere_lights_.push_back(static_cast<int>(punctual_.size()));
    punctual_.push_back(p);
    weights.push_back(power);
  }

  emissive_of_object_.assign(scene.objects.size(), -1);
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const Material& material = scene.material_of(scene.objects[i]);
    if (!material.is_emissive()) continue;
    const WorldMesh& mesh = geometry.mesh(static_cast<int>(i));
    if (mesh.triangle_count() == 0) continue;
    EmissiveObject e;
    e.factor = glm::max(material.emissive, glm::vec3(0.0f));
    e.texture = material.emissive_texture;
    e.first_light = weights.size();
    emissive_of_object_[i] = static_cast<int>(emissive_.size());
    emissive_.push_back(e);
    // Power of a two-sided Lambertian emitter: 2π · area · radiance (texture at its mean).
    const double radiance = std::max(0.0f, luminance(e.factor * textures.mean(e.texture)));
    for (size_t t = 0; t < mesh.triangle_count(); ++t) {
      triangles_.emplace_back(static_cast<int>(i), static_cast<int>(t));
      // Weight 0: never chosen, and emitter_pdf() is 0, so BSDF samples carry it all.
      weights.push_back(sample_emissive_meshes ? 2.0 * kPi * static_cast<double>(mesh.triangle_area(t)) * radiance
                                               : 0.0);
    }
  }
  distribution_ = DiscreteDistribution(weights);
}

glm::vec3 LightSet::punctual_falloff(const Punctual& light, glm::vec3 to_point, float distance) const {
  float factor = 1.0f;
  if (light.type == LightType::Spot) {
    // glTF's recommended smooth cone: a squared linear ramp in cos from the outer to the inner angle.
    const float scale = 1.0f / std::max(0.001f, light.cos_inner - light.cos_outer);
    const float t = std::clamp((glm::dot(light.direction, to_point) - light.cos_outer) * scale, 0.0f, 1.0f);
    factor *= t * t;
  }
  if (light.range > 0.0f && light.radius == 0.0f) {
    // glTF's recommended window, which reaches 0 at the range.
    const float r = distance / light.range;
    const float r2 = r * r;
    factor *= std::clamp(1.0f - r2 * r2, 0.0f, 1.0f);
  }
  return light.intensity * factor;
}

std::optional<LightSample> LightSet::sample_punctual(const Punctual& light, glm::vec3 point, glm::vec2 u) const {
  LightSample s;
  if (light.type == LightType::Directional) {
    s.direction = -light.direction;
    s.radiance = light.intensity;
    s.delta = true;
    s.infinite = true;
    return s;
  }
  const glm::vec3 to_center = light.position - point;
  const float distance = glm::length(to_center);
  if (!(distance > 0.0f)) return std::nullopt;
  const glm::vec3 axis = to_center / distance;
  if (light.radius == 0.0f) {
    s.direction = axis;
    s.target = light.position;
    s.radiance = punctual_falloff(light, -axis, distance) / (distance * distance);
    s.delta = true;
    return s;
  }
  if (distance <= light.radius * 1.0001f) return std::nullopt;  // inside the sphere: it lights nothing there
  const float one_minus_cos_max = sphere_cone_one_minus_cos(light.radius, distance);
  const glm::vec3 local = sample_uniform_cone(u, one_minus_cos_max);
  s.direction = Frame::from_z(axis).to_world(local);  // unit: an orthonormal frame and a unit vector
  // Distance along the sampled direction to the near side of the sphere.
  const float along = distance * local.z;
  const float t = along - std::sqrt(std::max(0.0f, light.radius * light.radius - distance * distance + along * along));
  s.target = point + t * s.direction;
  s.radiance = punctual_falloff(light, -axis, distance) / (kPi * light.radius * light.radius);
  s.pdf = uniform_cone_pdf(one_minus_cos_max);
  return s;
}

std::optional<LightSample> LightSet::sample_triangle(int object, int triangle, glm::vec3 point, glm::vec2 u) const {
  const WorldMesh& mesh = geometry_.mesh(object);
  const glm::vec2 b = sample_uniform_triangle(u);
  const SurfacePoint on_light = geometry_.surface_point(object, triangle, b.x, b.y);
  LightSample s;
  s.radiance = emitted(on_light);
  const glm::vec3 to_light = on_light.position - point;
  const float distance2 = glm::dot(to_light, to_light);
  if (!(distance2 > 0.0f)) return std::nullopt;
  s.direction = to_light / std::sqrt(distance2);
  const float cos_light = std::abs(glm::dot(on_light.geometric_normal, s.direction));
  const float area = mesh.triangle_area(static_cast<size_t>(triangle));
  if (!(cos_light > 1e-6f) || !(area > 0.0f)) return std::nullopt;
  s.target = on_light.position;
  s.pdf = distance2 / (area * cos_light);  // area density 1/A turned into solid angle
  return s;
}

std::optional<LightSample> LightSet::sample(glm::vec3 point, float u_select, glm::vec2 u) const {
  if (empty()) return std::nullopt;
  const size_t index = distribution_.sample(u_select);
  const float selection = distribution_.probability(index);
  std::optional<LightSample> s;
  if (index < punctual_.size()) {
    s = sample_punctual(punctual_[index], point, u);
  } else {
    const auto [object, triangle] = triangles_[index - punctual_.size()];
    s = sample_triangle(object, triangle, point, u);
  }
  if (!s) return std::nullopt;
  s->pdf = s->delta ? selection : s->pdf * selection;
  if (!(s->pdf > 0.0f) || !std::isfinite(s->pdf)) return std::nullopt;
  return s;
}

std::optional<SphereLightHit> LightSet::intersect_spheres(const Ray& ray, float t_max) const {
  std::optional<SphereLightHit> nearest;
  const float length = glm::length(ray.direction);
  const glm::vec3 d = ray.direction / length;
  for (size_t k = 0; k < sphere_lights_.size(); ++k) {
    const Punctual& light = punctual_[static_cast<size_t>(sphere_lights_[k])];
    const glm::vec3 oc = ray.origin - light.position;
    const float r2 = light.radius * light.radius;
    if (glm::dot(oc, oc) <= r2) continue;  // from inside: sphere lights are seen from outside only
    // Distance of closest approach, rather than b² − ac, which cancels for small distant spheres.
    const float along = glm::dot(oc, d);
    const glm::vec3 perpendicular = oc - along * d;
    const float discriminant = r2 - glm::dot(perpendicular, perpendicular);
    if (discriminant < 0.0f) continue;
    const float t = (-along - std::sqrt(discriminant)) / length;
    if (!(t > ray.tnear) || !(t < t_max)) continue;
    if (!nearest || t < nearest->t) nearest = SphereLightHit{static_cast<int>(k), t};
  }
  return nearest;
}

glm::vec3 LightSet::sphere_radiance(int light, glm::vec3 viewer) const {
  const Punctual& p = punctual_[static_cast<size_t>(sphere_lights_[static_cast<size_t>(light)])];
  const glm::vec3 to_viewer = viewer - p.position;
  const float distance = glm::length(to_viewer);
  if (!(distance > 0.0f)) return glm::vec3(0.0f);
  return punctual_falloff(p, to_viewer / distance, distance) / (kPi * p.radius * p.radius);
}

float LightSet::sphere_pdf(int light, glm::vec3 viewer) const {
  const size_t index = static_cast<size_t>(sphere_lights_[static_cast<size_t>(light)]);
  const Punctual& p = punctual_[index];
  const float distance = glm::length(viewer - p.position);
  if (distance <= p.radius * 1.0001f) return 0.0f;
  return distribution_.probability(index) * uniform_cone_pdf(sphere_cone_one_minus_cos(p.radius, distance));
}

glm::vec3 LightSet::emitted(const SurfacePoint& point) const {
  const int e = emissive_of_object_[static_cast<size_t>(point.object)];
  if (e < 0) return glm::vec3(0.0f);
  const EmissiveObject& emitter = emissive_[static_cast<size_t>(e)];
  if (emitter.texture < 0) return emitter.factor;
  return emitter.factor * glm::vec3(textures_.sample(emitter.texture, point.uv));
}

float LightSet::emitter_pdf(const SurfacePoint& point, glm::vec3 viewer) const {
  const int e = emissive_of_object_[static_cast<size_t>(point.object)];
  if (e < 0) return 0.0f;
  const size_t index = emissive_[static_cast<size_t>(e)].first_light + static_cast<size_t>(point.primitive);
  const glm::vec3 to_light = point.position - viewer;
  const float distance2 = glm::dot(to_light, to_light);
  const float cos_light = std::abs(glm::dot(point.geometric_normal, to_light)) / std::sqrt(distance2);
  const float area = geometry_.mesh(point.object).triangle_area(static_cast<size_t>(point.primitive));
  if (!(cos_light > 1e-6f) || !(area > 0.0f)) return 0.0f;
  return distribution_.probability(index) * distance2 / (area * cos_light);
}

}  // namespace rayfold
