#include "engine/trace/gold_renderer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <glm/common.hpp>
#include <glm/geometric.hpp>

#if defined(__SSE2__)
#include <pmmintrin.h>
#include <xmmintrin.h>
#endif

#include "engine/core/error.h"
#include "engine/core/thread_pool.h"
#include "engine/core/timing.h"
#include "engine/trace/bsdf.h"
#include "engine/trace/camera.h"
#include "engine/trace/embree_scene.h"
#include "engine/trace/lights.h"
#include "engine/trace/sampling.h"
#include "engine/trace/surface_tracer.h"
#include "engine/trace/texture.h"

namespace rayfold {
namespace {

constexpr int kTileSize = 16;

// Rays leave a surface from a point pushed off it along the geometric normal by this much
// (relative to the point's magnitude), so they cannot hit the triangle they start on.
constexpr float kRayOffset = 1e-4f;

// The texture-footprint cone widens by this fraction of each non-delta lobe's width: wide
// enough that lookups after a bounce read small, cached mip levels, narrow enough (a tenth of
// the lobe) that the blur is far below what the lobe itself averages over (texture.h).
constexpr float kConeSpreadPerLobeWidth = 0.1f;

float offset_scale(glm::vec3 p) {
  return kRayOffset * (1.0f + std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}));
}

glm::vec3 offset_point(glm::vec3 p, glm::vec3 normal, glm::vec3 direction) {
  const float side = glm::dot(direction, normal) >= 0.0f ? 1.0f : -1.0f;
  return p + (side * offset_scale(p)) * normal;
}

float max_component(glm::vec3 v) { return std::max({v.x, v.y, v.z}); }
bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Shadow rays cross at most this many smooth-dielectric surfaces; a light behind more is shadowed.
constexpr int kMaxGlassCrossings = 8;
// A reflected ray's distant light is what it meets past at most this many local surfaces.
constexpr int kMaxLocalCrossings = 16;
// The reflector's incident light is estimated with its own random sequence (PathSample::derived),
// so the path's own samples, and with them every other layer, stay the same bits.
constexpr uint64_t kReflectionSequence = 0x7265666c6563740aull, kDistantSequence = 0x64697374616e740aull;

// The numbers one path vertex draws (PathSample says which are Sobol points): the first two
// vertices' BSDF directions and light samples from groups 1 and 2, the rest from the stream, in
// trace_from's order.
struct VertexSamples {
  glm::vec2 direction{0.0f}, light{0.0f};
  float light_choice = 0.0f, lobe = 0.0f, roulette = 0.0f;

  static VertexSamples at(PathSample& u, int bounce) {
    VertexSamples v;
    Rng& rng = u.rng();
    if (bounce < 2) {
      const glm::vec4 g = u.group(static_cast<uint32_t>(1 + bounce));
      v.direction = {g.x, g.y};
      v.light = {g.z, g.w};
    } else {
      v.direction = rng.uniform2();
      v.light = rng.uniform2();
    }
    if (bounce == 0) {
      v.lobe = u.first().z;
      v.light_choice = u.first().w;
    } else {
      v.lobe = rng.uniform();
      v.light_choice = rng.uniform();
    }
    v.roulette = rng.uniform();
    return v;
  }
};

// What one camera sample contributes, by layer.
struct SampleRadiance {
  int object = -1;  // the first-hit object; -1: the primary ray hit no object
  glm::vec3 diffuse{0.0f};
  glm::vec3 specular{0.0f};
  glm::vec3 background{0.0f};
  // At a reflector (GoldRenderSettings::reflectors): its Fresnel reflectance, and the light its
  // reflection lobe gathers by layer, with whether that ray's first hit is local (1) or not (0).
  glm::vec3 fresnel{0.0f}, local{0.0f}, distant{0.0f};
  float local_hit = 0.0f;

  bool finite() const;
};

// Adds a contribution, split into its diffuse and specular parts, to a sample's layers. Firefly
// control: both parts are scaled together so their channel sum is at most `limit` (0: no limit),
// which keeps the layers' sum the clamped total, so combined = Σ layers still holds.
void add_clamped(SampleRadiance& out, glm::vec3 diffuse, glm::vec3 specular, float limit) {
  if (limit > 0.0f) {
    const glm::vec3 total = diffuse + specular;
    const float sum = std::abs(total.x) + std::abs(total.y) + std::abs(total.z);
    if (sum > limit) {
      const float scale = limit / sum;
      diffuse *= scale;
      specular *= scale;
    }
  }
  out.diffuse += diffuse;
  out.specular += specular;
}

struct RayCounts {
  uint64_t primary = 0;
  uint64_t secondary = 0;
  uint64_t shadow = 0;
};

// Per-object material data the tracer needs at every hit.
struct ObjectShading {
  const Material* material = nullptr;
  glm::vec3 sigma{0.0f};      // Beer absorption coefficient inside (KHR_materials_volume), per metre
  bool smooth_glass = false;  // a smooth dielectric part, which shadow rays may cross
};

// What a path carries from one vertex to the next.
struct PathState {
  // Throughput after the first hit, by the lobe family of the first scattering event: every
  // later contribution C adds β_diffuse·C to the diffuse layer and β_specular·C to the specular.
  glm::vec3 beta_diffuse{0.0f}, beta_specular{0.0f};
  float eta_scale = 1.0f;  // the η² that refraction divided out of β, undone for roulette
  // A ray cone for texture level of detail: its world-space width at the current hit and how
  // fast it grows with distance. It stays 0 through mirrors and glass.
  float cone_width = 0.0f, cone_spread = 0.0f;
  // The vertex the path came from and how it was sampled, to weigh light the BSDF sample hit
  // against the light sample that could have found it.
  glm::vec3 previous_point{0.0f};
  float previous_pdf = 0.0f;
  bool previous_delta = true;
  // Since its last non-delta scattering, where a light sample was taken, the path has only been
  // refracted through smooth glass, this many times. A light it finds so, the light sample
  // already found through the glass (shadows_through_glass), so it must not count twice.
  bool after_light_sample = false;
  int glass_crossings = 0;
  // The camera path's vertex at which this path starts: 0 for a camera ray's, 1 for the light a
  // reflector's lobe gathers; the clamps count vertices from the eye.
  int first_vertex = 0;

  bool through_glass_after_light_sample() const { return after_light_sample && glass_crossings > 0; }

  void add(glm::vec3 radiance, float clamp, SampleRadiance& out) const {
    add_clamped(out, beta_diffuse * radiance, beta_specular * radiance, clamp);
  }
};

// The texture filter width in uv units at `point` seen along `wo` (0: the finest level).
float texture_footprint(const PathState& path, const SurfacePoint& point, glm::vec3 wo) {
  float footprint = 0.0f;
  if (path.cone_width > 0.0f) {
    // The cone's cross-section stretches by 1/cos on a slanted surface (capped at 4×).
    const float cos_view = std::max(0.25f, std::abs(glm::dot(wo, point.geometric_normal)));
    footprint = path.cone_width * point.uv_per_length / cos_view;
  }
  return footprint;
}

class PathTracer {
 public:
  PathTracer(const Scene& scene, const EmbreeScene& geometry, const TextureSet& textures, const LightSet& lights,
             const GoldRenderSettings& settings)
      : geometry_(geometry), textures_(textures), lights_(lights), settings_(settings) {
    shading_.resize(scene.objects.size());
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      const Material& m = scene.material_of(scene.objects[i]);
      shading_[i].material = &m;
      shading_[i].smooth_glass = m.transmission > 0.0f && m.metallic < 1.0f && m.roughness < kMirrorRoughness;
      has_smooth_glass_ = has_smooth_glass_ || shading_[i].smooth_glass;
      if (m.transmission > 0.0f && std::isfinite(m.attenuation_distance) && m.attenuation_distance > 0.0f) {
        // σ = −ln(colour)/distance, so colour^(d/distance) = exp(−σ d); a black channel absorbs all.
        for (int c = 0; c < 3; ++c)
          shading_[i].sigma[c] = m.attenuation_color[c] > 0.0f
                                     ? -std::log(m.attenuation_color[c]) / m.attenuation_distance
                                     : std::numeric_limits<float>::infinity();
      }
    }
    reflector_of_.assign(scene.objects.size(), -1);
    for (size_t r = 0; r < settings.reflectors.size(); ++r) {
      const ReflectorSettings& reflector = settings.reflectors[r];
      const auto valid = [&](int object) { return object >= 0 && size_t(object) < scene.objects.size(); };
      if (!valid(reflector.object) || !std::all_of(reflector.near.begin(), reflector.near.end(), valid))
        throw internal_error("reflector {} names an object the scene does not have", r);
      if (reflector_of_[size_t(reflector.object)] >= 0)
        throw internal_error("object {} is listed as a reflector twice", reflector.object);
      reflector_of_[size_t(reflector.object)] = static_cast<int>(r);
    }
  }

  // A camera ray's contribution: what it hits first, and the path from there.
  SampleRadiance trace(Ray ray, PathSample& u, RayCounts& counts) const;
  // The path from a first hit at `point` seen from direction `wo` (unit, towards the viewer):
  // adds its radiance to out.diffuse and out.specular. The camera ray and the texture tracer
  // (texture_tracer.h) both enter here, so their light transport is the same.
  // first_vertex: see PathState; a path starting at 1 takes in emission at its first hit fully.
  void trace_from(SurfacePoint point, glm::vec3 wo, PathSample& u, RayCounts& counts, SampleRadiance& out,
                  int first_vertex = 0) const;

 private:
  // A reflector's layers at a camera sample's first hit on it: out.fresnel, out.local,
  // out.local_hit and out.distant (docs/layers.md, version 2).
  void trace_reflection(const SurfacePoint& point, glm::vec3 wo, int reflector, const PathSample& u, RayCounts& counts,
                        SampleRadiance& out) const;
  // The radiance a path from `point` brings back along `wo`, starting at the camera path's vertex 1.
  glm::vec3 incident_radiance(const SurfacePoint& point, glm::vec3 wo, PathSample u, RayCounts& counts) const;
  bool is_local(int reflector, int object) const {
    const ReflectorSettings& r = settings_.reflectors[static_cast<size_t>(reflector)];
    return object == r.object || std::find(r.near.begin(), r.near.end(), object) != r.near.end();
  }

  // The steps of one path vertex, in trace_from's order.
  void add_emission(const SurfacePoint& point, int bounce, const PathState& path, SampleRadiance& out) const;
  void sample_light(const SurfacePoint& point, const Bsdf& bsdf, int bounce, bool continues, const VertexSamples& u,
                    RayCounts& counts, const PathState& path, SampleRadiance& out) const;
  std::optional<BsdfSample> next_direction(const Bsdf& bsdf, int bounce, const VertexSamples& u, PathState& path) const;
  bool follow(const BsdfSample& scatter, int bounce, SurfacePoint& point, glm::vec3& wo, RayCounts& counts,
              PathState& path, SampleRadiance& out) const;
  // What of a light sample's radiance reaches the shadow ray's origin: 0 behind an occluder, the
  // product of the smooth dielectrics' transmission and absorption it crosses (`crossed`: any).
  glm::vec3 shadow_transmittance(Ray ray, bool& crossed, RayCounts& counts) const;

  // The clamp of light that reaches camera-path vertex `vertex` (0: the first hit) from an
  // emitter: direct at the first hit, indirect beyond it.
  float clamp_at(int vertex) const { return vertex == 0 ? settings_.clamp_direct : settings_.clamp_indirect; }
  float clamp_at(const PathState& path, int bounce) const { return clamp_at(path.first_vertex + bounce); }

  // footprint: the texture filter width in uv units (0: the finest level).
  MaterialPoint material_at(const SurfacePoint& point, float footprint) const {
    const Material& m = *shading_[static_cast<size_t>(point.object)].material;
    MaterialPoint p;
    p.base_color = glm::vec3(m.base_color);
    if (m.base_color_texture >= 0)
      p.base_color *= glm::vec3(textures_.sample(m.base_color_texture, point.uv, footprint));
    p.metallic = m.metallic;
    p.roughness = m.roughness;
    p.transmission = m.transmission;
    p.ior = m.ior;
    return p;
  }

  const EmbreeScene& geometry_;
  const TextureSet& textures_;
  const LightSet& lights_;
  const GoldRenderSettings& settings_;
  std::vector<ObjectShading> shading_;
  std::vector<int> reflector_of_;  // per object: its index in settings_.reflectors, or -1
  bool has_smooth_glass_ = false;
};

bool SampleRadiance::finite() const {
  for (const glm::vec3& v : {diffuse, specular, background, fresnel, local, distant})
    if (!rayfold::finite(v)) return false;
  return true;
}

SampleRadiance PathTracer::trace(Ray ray, PathSample& u, RayCounts& counts) const {
  SampleRadiance out;
  const Hit hit = geometry_.intersect(ray, RayCoherence::Coherent);
  ++counts.primary;
  // A sphere light seen directly belongs to no object, so it goes to the background layer.
  if (auto sphere = lights_.intersect_spheres(ray, hit.found() ? hit.t : ray.tfar)) {
    out.background = lights_.sphere_radiance(sphere->light, ray.origin);
    return out;
  }
  if (!hit.found()) return out;
  out.object = hit.object;
  const SurfacePoint point = geometry_.surface_point(hit);
  const glm::vec3 wo = -glm::normalize(ray.direction);
  trace_from(point, wo, u, counts, out);
  if (const int reflector = reflector_of_[static_cast<size_t>(hit.object)]; reflector >= 0)
    trace_reflection(point, wo, reflector, u, counts, out);
  return out;
}

// The reflection lobe's own estimate, beside the path: a direction drawn from the lobe alone (the
// mirror direction of a perfect mirror), and the light along it with no Fresnel factor. Its first
// hit decides the layer; past a local one the ray goes on through local surfaces to the distant
// light, which is then what a distant environment map must show behind the local one.
void PathTracer::trace_reflection(const SurfacePoint& point, glm::vec3 wo, int reflector, const PathSample& u,
                                  RayCounts& counts, SampleRadiance& out) const {
  const Bsdf bsdf(material_at(point, 0.0f), point, wo);
  out.fresnel = bsdf.reflectance();
  const PathSample v = u.derived(kReflectionSequence);
  const std::optional<glm::vec3> wi = bsdf.sample_reflection(glm::vec2(v.first()));
  if (!wi) return;
  Ray ray;
  ray.origin = offset_point(point.position, bsdf.normal_toward_wo(), *wi);
  ray.direction = *wi;
  for (int crossing = 0; crossing <= kMaxLocalCrossings; ++crossing) {
    const Hit hit = geometry_.intersect(ray);
    ++counts.secondary;
    if (const std::optional<SphereLightHit> sphere = lights_.intersect_spheres(ray, hit.found() ? hit.t : ray.tfar)) {
      out.distant = lights_.sphere_radiance(sphere->light, point.position);
      return;
    }
    if (!hit.found()) return;  // nothing beyond: the distant light is 0
    const SurfacePoint p = geometry_.surface_point(hit);
    if (!is_local(reflector, hit.object)) {
      out.distant = incident_radiance(p, -ray.direction, v.derived(kDistantSequence), counts);
      return;
    }
    if (crossing == 0) {
      out.local = incident_radiance(p, -ray.direction, v, counts);
      out.local_hit = 1.0f;
    }
    ray.origin = offset_point(p.position, p.geometric_normal, ray.direction);
    ray.tnear = 0.0f;
    ray.tfar = std::numeric_limits<float>::infinity();
  }
}

glm::vec3 PathTracer::incident_radiance(const SurfacePoint& point, glm::vec3 wo, PathSample u,
                                        RayCounts& counts) const {
  SampleRadiance r;
  r.object = point.object;
  trace_from(point, wo, u, counts, r, /*first_vertex=*/1);
  return r.diffuse + r.specular;
}

void PathTracer::trace_from(SurfacePoint point, glm::vec3 wo, PathSample& u, RayCounts& counts, SampleRadiance& out,
                            int first_vertex) const {
  PathState path;
  path.first_vertex = first_vertex;
  // A path that starts beyond the eye's first vertex carries what it finds as it is.
  if (first_vertex > 0) path.beta_specular = glm::vec3(1.0f);
  for (int bounce = 0;; ++bounce) {
    add_emission(point, bounce, path, out);
    const Bsdf bsdf(material_at(point, texture_footprint(path, point, wo)), point, wo);
    if (bsdf.is_black()) break;
    const bool continues = bounce < settings_.max_bounces;
    const VertexSamples vertex = VertexSamples::at(u, bounce);
    if (bsdf.has_non_delta() && !lights_.empty())
      sample_light(point, bsdf, bounce, continues, vertex, counts, path, out);
    if (!continues) break;
    const std::optional<BsdfSample> scatter = next_direction(bsdf, bounce, vertex, path);
    if (!scatter) break;
    if (!follow(*scatter, bounce, point, wo, counts, path, out)) break;
  }
}

// Emission: seen directly it is no diffuse interaction, so it joins the object's specular
// layer (as Cycles' Emit pass does on import, docs/layers.md); hit by a BSDF sample it is
// weighted against the light sample that could have found it.
void PathTracer::add_emission(const SurfacePoint& point, int bounce, const PathState& path, SampleRadiance& out) const {
  const glm::vec3 emitted = lights_.emitted(point);
  if (max_component(emitted) > 0.0f) {
    if (bounce == 0 && path.first_vertex == 0) {
      add_clamped(out, glm::vec3(0.0f), emitted, settings_.clamp_direct);
    } else if (!(settings_.shadows_through_glass && lights_.samples_emissive_meshes() &&
                 path.through_glass_after_light_sample())) {
      // previous_delta holds at a later path's first vertex: no light sample looked for it.
      const float w = path.previous_delta
                          ? 1.0f
                          : power_heuristic(path.previous_pdf, lights_.emitter_pdf(point, path.previous_point));
      path.add(emitted * w, clamp_at(path, bounce - 1), out);
    }
  }
}

// Next-event estimation through the non-delta lobes: a light sample and its shadow ray. At the
// first hit the BSDF's own split by family decides the layer; later, the path's throughput.
void PathTracer::sample_light(const SurfacePoint& point, const Bsdf& bsdf, int bounce, bool continues,
                              const VertexSamples& u, RayCounts& counts, const PathState& path,
                              SampleRadiance& out) const {
  if (const std::optional<LightSample> light = lights_.sample(point.position, u.light_choice, u.light)) {
    float bsdf_pdf = 0.0f;
    const BsdfValue f = bsdf.eval(light->direction, &bsdf_pdf);
    if (max_component(f.diffuse + f.specular) > 0.0f) {
      Ray shadow;
      shadow.origin = offset_point(point.position, point.geometric_normal, light->direction);
      shadow.direction = light->direction;
      shadow.tfar = light->infinite ? std::numeric_limits<float>::infinity()
                                    : glm::length(light->target - shadow.origin) - 2.0f * offset_scale(light->target);
      bool crossed = false;
      const glm::vec3 transmittance =
          shadow.tfar > 0.0f ? shadow_transmittance(shadow, crossed, counts) : glm::vec3(0.0f);
      if (max_component(transmittance) > 0.0f) {
        // With no BSDF sample to follow (the last vertex), light sampling carries it all; so it
        // does through glass, where the BSDF sample is refracted away from the light.
        const float w = light->delta || !continues || crossed ? 1.0f : power_heuristic(light->pdf, bsdf_pdf);
        const glm::vec3 scale = light->radiance * transmittance * (bsdf.cos_theta(light->direction) * w / light->pdf);
        if (bounce == 0) {
          add_clamped(out, f.diffuse * scale, f.specular * scale, clamp_at(path, bounce));
        } else {
          path.add((f.diffuse + f.specular) * scale, clamp_at(path, bounce), out);
        }
      }
    }
  }
}

// The BSDF sample the path continues along, with the throughput, η² and cone spread updated
// for it; nothing when the BSDF gives none or Russian roulette ends the path.
std::optional<BsdfSample> PathTracer::next_direction(const Bsdf& bsdf, int bounce, const VertexSamples& u,
                                                     PathState& path) const {
  std::optional<BsdfSample> scatter = bsdf.sample(u.lobe, u.direction);
  if (!scatter) return std::nullopt;
  if (bounce == 0) {
    path.beta_diffuse = scatter->weight_diffuse;
    path.beta_specular = scatter->weight_specular;
  } else {
    const glm::vec3 weight = scatter->weight_diffuse + scatter->weight_specular;
    path.beta_diffuse *= weight;
    path.beta_specular *= weight;
  }
  if (scatter->transmitted) path.eta_scale *= scatter->eta * scatter->eta;
  path.cone_spread += kConeSpreadPerLobeWidth * scatter->lobe_width;
  if (!scatter->delta) {
    path.after_light_sample = true;
    path.glass_crossings = 0;
  } else if (scatter->transmitted) {
    ++path.glass_crossings;
  } else {
    path.after_light_sample = false;  // a mirror: what it shows, no light sample looked for
  }
  if (bounce >= settings_.roulette_after) {
    // Survive with probability ~ throughput, so dim paths end early without bias.
    const float survive = std::min(1.0f, max_component((path.beta_diffuse + path.beta_specular) * path.eta_scale));
    if (!(u.roulette < survive)) return std::nullopt;
    path.beta_diffuse /= survive;
    path.beta_specular /= survive;
  }
  return scatter;
}

// Traces `scatter` from `point` to the path's next vertex, which becomes `point` (seen along
// `wo`); false when the path ends there: on a sphere light, escaping, or with no throughput left.
bool PathTracer::follow(const BsdfSample& scatter, int bounce, SurfacePoint& point, glm::vec3& wo, RayCounts& counts,
                        PathState& path, SampleRadiance& out) const {
  path.previous_point = point.position;
  path.previous_pdf = scatter.pdf;
  path.previous_delta = scatter.delta;
  Ray ray;
  ray.origin = offset_point(point.position, point.geometric_normal, scatter.wi);
  ray.direction = scatter.wi;
  const Hit hit = geometry_.intersect(ray);
  ++counts.secondary;
  if (hit.found()) path.cone_width += path.cone_spread * hit.t;
  const std::optional<SphereLightHit> sphere = lights_.intersect_spheres(ray, hit.found() ? hit.t : ray.tfar);

  // Beer's law: a ray leaving a transmissive object toward its back side travels inside it.
  const ObjectShading& here = shading_[static_cast<size_t>(point.object)];
  if (max_component(here.sigma) > 0.0f && glm::dot(scatter.wi, point.geometric_normal) < 0.0f) {
    const float distance = sphere ? sphere->t : hit.t;  // an open mesh lets it run to infinity
    glm::vec3 transmittance(1.0f);
    for (int c = 0; c < 3; ++c)
      if (here.sigma[c] > 0.0f) transmittance[c] = std::exp(-here.sigma[c] * distance);
    path.beta_diffuse *= transmittance;
    path.beta_specular *= transmittance;
  }

  if (sphere) {
    if (settings_.shadows_through_glass && path.through_glass_after_light_sample()) return false;
    const float w = path.previous_delta
                        ? 1.0f
                        : power_heuristic(path.previous_pdf, lights_.sphere_pdf(sphere->light, point.position));
    path.add(lights_.sphere_radiance(sphere->light, point.position) * w, clamp_at(path, bounce), out);
    return false;  // lights are not scattering surfaces
  }
  if (!hit.found()) return false;  // glTF has no environment: escaping rays carry nothing
  if (max_component(path.beta_diffuse + path.beta_specular) <= 0.0f) return false;
  point = geometry_.surface_point(hit);
  wo = -glm::normalize(ray.direction);
  return true;
}

// Through a smooth dielectric a shadow ray goes straight on, losing the Fresnel reflection at each
// surface and the transmission's tint, and inside it Beer's absorption: the caustic-free stand-in
// for light refracted toward the point, which no light sample can find (docs/layers.md).
glm::vec3 PathTracer::shadow_transmittance(Ray ray, bool& crossed, RayCounts& counts) const {
  crossed = false;
  // Most shadow rays meet nothing: Embree's any-hit query answers those fastest. Only a blocked
  // one, in a scene with glass, is walked hit by hit to see whether glass alone blocks it.
  ++counts.shadow;
  if (!geometry_.occluded(ray)) return glm::vec3(1.0f);
  if (!settings_.shadows_through_glass || !has_smooth_glass_) return glm::vec3(0.0f);
  glm::vec3 transmittance(1.0f);
  for (int crossing = 0;; ++crossing) {
    const Hit hit = geometry_.intersect(ray);
    if (!hit.found()) return transmittance;
    const ObjectShading& glass = shading_[static_cast<size_t>(hit.object)];
    if (!glass.smooth_glass || crossing == kMaxGlassCrossings) return glm::vec3(0.0f);
    const SurfacePoint p = geometry_.surface_point(hit);
    const MaterialPoint m = material_at(p, 0.0f);
    // Positive: the ray enters through the glTF front side; negative: it leaves from inside.
    const float cos_i = -glm::dot(ray.direction, p.geometric_normal);
    const float reflected = fresnel_dielectric(cos_i, std::max(m.ior, 1.0f));
    transmittance *= (1.0f - std::clamp(m.metallic, 0.0f, 1.0f)) * std::clamp(m.transmission, 0.0f, 1.0f) *
                     (1.0f - reflected) * glm::clamp(m.base_color, 0.0f, 1.0f);
    if (cos_i < 0.0f)
      for (int c = 0; c < 3; ++c)
        if (glass.sigma[c] > 0.0f) transmittance[c] *= std::exp(-glass.sigma[c] * hit.t);
    crossed = true;
    if (!(max_component(transmittance) > 0.0f)) return glm::vec3(0.0f);
    ray.origin = offset_point(p.position, p.geometric_normal, ray.direction);
    ray.tnear = 0.0f;
    ray.tfar -= hit.t;
    if (!(ray.tfar > 0.0f)) return transmittance;
    ++counts.shadow;
  }
}

// A pixel's sums over its samples, for the objects its samples hit first (a handful at most).
struct PixelSums {
  struct Entry {
    int object;
    uint32_t hits;
    glm::dvec3 diffuse, specular;
    glm::dvec3 fresnel{0.0}, local{0.0}, distant{0.0};  // a reflector's (SampleRadiance)
    double local_hits = 0.0;
  };
  std::vector<Entry> objects;
  uint32_t background_hits = 0;
  glm::dvec3 background{0.0};

  void clear() {
    objects.clear();
    background_hits = 0;
    background = glm::dvec3(0.0);
  }

  void add(const SampleRadiance& s) {
    if (s.object < 0) {
      ++background_hits;
      background += glm::dvec3(s.background);
      return;
    }
    auto it = std::find_if(objects.begin(), objects.end(), [&](const Entry& e) { return e.object == s.object; });
    if (it == objects.end()) it = objects.insert(objects.end(), Entry{s.object, 0, glm::dvec3(0.0), glm::dvec3(0.0)});
    ++it->hits;
    it->diffuse += glm::dvec3(s.diffuse);
    it->specular += glm::dvec3(s.specular);
    it->fresnel += glm::dvec3(s.fresnel);
    it->local += glm::dvec3(s.local);
    it->distant += glm::dvec3(s.distant);
    it->local_hits += double(s.local_hit);
  }
};

// Flush-to-zero and denormals-are-zero for the worker's float math, as Embree recommends for
// speed; every tile runs under the same mode, so results stay independent of the schedule.
class FastFloatMode {
 public:
#if defined(__SSE2__)
  FastFloatMode() : saved_(_mm_getcsr()) {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
  }
  ~FastFloatMode() { _mm_setcsr(saved_); }

 private:
  unsigned saved_;
#endif
};

// The settings the path itself uses, which the texture tracer shares.
void validate_path_settings(const GoldRenderSettings& s) {
  if (s.max_bounces < 0) throw bad_input("max bounces must not be negative, not {}", s.max_bounces);
  if (s.roulette_after < 0) throw bad_input("roulette_after must not be negative, not {}", s.roulette_after);
}

void validate(const GoldRenderSettings& s) {
  if (s.width < 1 || s.height < 1) throw bad_input("gold render size {}x{} must be positive", s.width, s.height);
  if (s.samples_per_pixel < 1) throw bad_input("samples per pixel must be at least 1, not {}", s.samples_per_pixel);
  if (!(s.clamp_direct >= 0.0f) || !(s.clamp_indirect >= 0.0f))
    throw bad_input("clamps must not be negative (0 turns one off), not {} and {}", s.clamp_direct, s.clamp_indirect);
  if (!(s.noise_threshold >= 0.0f) || !std::isfinite(s.noise_threshold))
    throw bad_input("the noise threshold must not be negative (0 turns adaptive sampling off), not {}",
                    s.noise_threshold);
  if (s.noise_threshold > 0.0f && (s.min_samples < 1 || s.min_samples > s.samples_per_pixel))
    throw bad_input("min_samples must be between 1 and samples_per_pixel ({}), not {}", s.samples_per_pixel,
                    s.min_samples);
  validate_path_settings(s);
}

// Cycles' per-pixel error estimate (adaptive_sampling.h, after Dammertz et al. 2010): the
// channel-summed difference between the mean of all n samples and the mean of the odd-numbered
// ones, over the square root of the mean's channel sum — divided by 5, because Cycles compares
// that estimate with five times the threshold its user sets (Integrator::get_adaptive_sampling,
// "an arbitrary factor that ... gives arguably more intuitive values"). In these units a pixel
// stops where its error is below noise_threshold, as a Cycles pixel does at the same setting.
constexpr double kCyclesThresholdScale = 5.0;
double pixel_error(const glm::dvec3& all, const glm::dvec3& odd, uint32_t n) {
  if (n < 2) return INFINITY;
  const glm::dvec3 mean = all / double(n), half = odd * (2.0 / double(n));
  const glm::dvec3 d = glm::abs(mean - half);
  return (d.x + d.y + d.z) / (1e-4 + std::sqrt(std::max(0.0, mean.x + mean.y + mean.z))) / kCyclesThresholdScale;
}

// Adaptive sampling checks a pixel's error every this many samples past the minimum.
constexpr uint32_t kAdaptiveStep = 4;

}  // namespace

GoldLayers render_gold(const Scene& scene, const Camera& camera, const GoldRenderSettings& settings,
                       GoldRenderStats* stats, const std::function<void(uint64_t)>& progress) {
  const auto start = Clock::now();
  validate(settings);
  const int width = settings.width, height = settings.height;
  const auto samples = static_cast<uint32_t>(settings.samples_per_pixel);

  ThreadPool pool(settings.threads);
  const EmbreeDevice device(pool.size());
  const EmbreeScene geometry(device, scene);
  const TextureSet textures(scene);
  const LightSet lights(scene, geometry, textures, settings.sample_emissive_meshes);
  const PinholeCamera pinhole(scene, camera, width, height);
  const PathTracer tracer(scene, geometry, textures, lights, settings);

  GoldLayers layers;
  layers.width = width;
  layers.height = height;
  const glm::vec4 black(0.0f, 0.0f, 0.0f, 1.0f);
  layers.background = Image(width, height, black);
  layers.objects.resize(scene.objects.size());
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    ObjectLayers& o = layers.objects[i];
    o.name = scene.objects[i].name;
    o.coverage = Image(width, height);
    o.diffuse = Image(width, height, black);
    o.specular = Image(width, height, black);
  }
  // Reflections in the objects' order, as gold_layers.h has them.
  std::vector<ReflectorSettings> reflectors = settings.reflectors;
  std::sort(reflectors.begin(), reflectors.end(), [](const auto& a, const auto& b) { return a.object < b.object; });
  std::vector<int> reflection_of(scene.objects.size(), -1);
  for (const ReflectorSettings& r : reflectors) {
    reflection_of.at(static_cast<size_t>(r.object)) = static_cast<int>(layers.reflections.size());
    ReflectionLayers& reflection = layers.reflections.emplace_back();
    reflection.object = scene.objects[static_cast<size_t>(r.object)].name;
    reflection.fresnel = Image(width, height, black);
    reflection.local = Image(width, height, glm::vec4(0.0f));
    reflection.distant = Image(width, height, black);
  }

  const int tiles_x = (width + kTileSize - 1) / kTileSize;
  const int tiles_y = (height + kTileSize - 1) / kTileSize;
  const size_t tile_count = static_cast<size_t>(tiles_x) * static_cast<size_t>(tiles_y);
  std::atomic<uint64_t> primary{0}, secondary{0}, shadow{0}, taken{0}, tiles_done{0};
  std::vector<float> errors(static_cast<size_t>(width) * static_cast<size_t>(height));
  const bool adaptive = settings.noise_threshold > 0.0f;
  const auto min_samples = static_cast<uint32_t>(std::max(settings.min_samples, 2));

  // Every pixel's running sums. Without adaptive sampling one round takes all the samples; with it,
  // rounds of kAdaptiveStep samples each, and after each round (past min_samples) the convergence
  // test of every pixel, then Cycles' neighbour filter: a pixel stops only when it and the eight
  // around it pass, so one lucky estimate does not stop a noisy region. Each pixel's samples are
  // its own random streams whatever the rounds, and the rounds are fixed, so the bits are too.
  struct PixelState {
    PixelSums sums;
    glm::dvec3 all{0.0}, odd{0.0};  // combined radiance of all samples and of the odd-numbered ones
    uint32_t taken = 0;
    bool done = false;
  };
  std::vector<PixelState> pixels(static_cast<size_t>(width) * static_cast<size_t>(height));
  auto pixel_at = [&](int x, int y) -> PixelState& {
    return pixels[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)];
  };
  auto render_tile = [&](size_t tile, uint32_t until) {
    const FastFloatMode float_mode;
    const int x0 = static_cast<int>(tile % static_cast<size_t>(tiles_x)) * kTileSize;
    const int y0 = static_cast<int>(tile / static_cast<size_t>(tiles_x)) * kTileSize;
    const int x1 = std::min(width, x0 + kTileSize), y1 = std::min(height, y0 + kTileSize);
    RayCounts counts;
    uint64_t tile_samples = 0;
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) {
        PixelState& pixel = pixel_at(x, y);
        if (pixel.done) continue;
        const uint64_t pixel_key = hash_sample(settings.seed, static_cast<uint32_t>(x), static_cast<uint32_t>(y), ~0u);
        for (uint32_t s = pixel.taken; s < until; ++s) {
          PathSample u(pixel_key, s);
          const glm::vec2 film = film_position(settings.filter, x, y, u.first());
          SampleRadiance r = tracer.trace(pinhole.ray(film), u, counts);
          // A NaN or infinity from a degenerate configuration would poison the pixel's mean;
          // the sample keeps its coverage and loses its radiance.
          if (!r.finite()) {
            r.diffuse = r.specular = r.background = r.fresnel = r.local = r.distant = glm::vec3(0.0f);
            r.local_hit = 0.0f;
          }
          pixel.sums.add(r);
          const glm::dvec3 c(r.diffuse + r.specular + r.background);
          pixel.all += c;
          if (s % 2 == 1) pixel.odd += c;
        }
        tile_samples += until - pixel.taken;
        pixel.taken = until;
      }
    }
    primary += counts.primary;
    secondary += counts.secondary;
    shadow += counts.shadow;
    taken += tile_samples;
    if (progress && !adaptive) progress(++tiles_done);
  };
  const uint32_t first_check = std::min(samples, (min_samples + kAdaptiveStep - 1) / kAdaptiveStep * kAdaptiveStep);
  for (uint32_t until = adaptive ? first_check : samples;; until = std::min(samples, until + kAdaptiveStep)) {
    pool.parallel_for(0, tile_count, [&](size_t tile) { render_tile(tile, until); });
    if (!adaptive || until >= samples) break;
    std::vector<uint8_t> passes(pixels.size());
    for (size_t i = 0; i < pixels.size(); ++i)
      passes[i] = pixels[i].done ||
                  pixel_error(pixels[i].all, pixels[i].odd, pixels[i].taken) < double(settings.noise_threshold);
    bool all_done = true;
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        PixelState& pixel = pixel_at(x, y);
        if (pixel.done) continue;
        bool neighbourhood = true;
        for (int dy = -1; dy <= 1 && neighbourhood; ++dy)
          for (int dx = -1; dx <= 1 && neighbourhood; ++dx) {
            const int nx = x + dx, ny = y + dy;
            if (nx >= 0 && ny >= 0 && nx < width && ny < height)
              neighbourhood = passes[static_cast<size_t>(ny) * static_cast<size_t>(width) + static_cast<size_t>(nx)];
          }
        pixel.done = neighbourhood;
        all_done = all_done && pixel.done;
      }
    if (all_done) break;
  }

  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const PixelState& pixel = pixel_at(x, y);
      errors[static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)] =
          static_cast<float>(pixel_error(pixel.all, pixel.odd, pixel.taken));
      const double inv = 1.0 / static_cast<double>(pixel.taken);
      for (const PixelSums::Entry& e : pixel.sums.objects) {
        ObjectLayers& o = layers.objects[static_cast<size_t>(e.object)];
        const auto coverage = static_cast<float>(e.hits * inv);
        o.coverage.at(x, y) = glm::vec4(coverage);
        // Radiance premultiplied by coverage (the sum over all samples, not just o's, over N);
        // alpha 1, as docs/layers.md has readers return it.
        o.diffuse.at(x, y) = glm::vec4(glm::vec3(e.diffuse * inv), 1.0f);
        o.specular.at(x, y) = glm::vec4(glm::vec3(e.specular * inv), 1.0f);
        if (const int r = reflection_of[static_cast<size_t>(e.object)]; r >= 0) {
          ReflectionLayers& reflection = layers.reflections[static_cast<size_t>(r)];
          reflection.fresnel.at(x, y) = glm::vec4(glm::vec3(e.fresnel * inv), 1.0f);
          reflection.local.at(x, y) = glm::vec4(glm::vec3(e.local * inv), float(e.local_hits * inv));
          reflection.distant.at(x, y) = glm::vec4(glm::vec3(e.distant * inv), 1.0f);
        }
      }
      layers.background.at(x, y) = glm::vec4(glm::vec3(pixel.sums.background * inv), 1.0f);
    }
  }
  if (progress && adaptive) progress(tile_count);

  // combined from the stored layers in one fixed order, so the identity
  // combined = Σ_o (diffuse_o + specular_o) + background holds to one float rounding.
  layers.combined = Image(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      glm::dvec3 sum(layers.background.at(x, y));
      for (const ObjectLayers& o : layers.objects)
        sum += glm::dvec3(o.diffuse.at(x, y)) + glm::dvec3(o.specular.at(x, y));
      layers.combined.at(x, y) = glm::vec4(glm::vec3(sum), 1.0f);
    }
  }

  layers.attributes["renderer"] = "rayfold-gold";
  layers.attributes["renderer_version"] = "2";
  layers.attributes["width"] = std::to_string(width);
  layers.attributes["height"] = std::to_string(height);
  layers.attributes["samples_per_pixel"] = std::to_string(samples);
  layers.attributes["requested_samples_per_pixel"] = std::to_string(settings.samples_per_pixel);
  layers.attributes["max_bounces"] = std::to_string(settings.max_bounces);
  layers.attributes["roulette_after"] = std::to_string(settings.roulette_after);
  layers.attributes["seed"] = std::to_string(settings.seed);
  layers.attributes["clamp_direct"] = fmt::format("{}", settings.clamp_direct);
  layers.attributes["clamp_indirect"] = fmt::format("{}", settings.clamp_indirect);
  if (adaptive) {
    layers.attributes["noise_threshold"] = fmt::format("{}", settings.noise_threshold);
    layers.attributes["min_samples"] = std::to_string(min_samples);
  }
  layers.attributes["filter"] =
      fmt::format("gaussian sigma={} radius={}", settings.filter.sigma(), settings.filter.radius());
  layers.attributes["camera"] = camera.name;

  if (stats) {
    stats->primary_rays = primary;
    stats->secondary_rays = secondary;
    stats->shadow_rays = shadow;
    stats->camera_samples = taken;
    // A pixel that saw nothing has an error of 0; one with a single sample, none yet (infinite):
    // the statistics take the finite ones.
    std::erase_if(errors, [](float e) { return !std::isfinite(e); });
    if (!errors.empty()) {
      double sum = 0.0;
      for (float e : errors) sum += e;
      stats->noise_mean = sum / double(errors.size());
      const size_t k = std::min(errors.size() - 1, static_cast<size_t>(0.99 * double(errors.size())));
      std::nth_element(errors.begin(), errors.begin() + std::ptrdiff_t(k), errors.end());
      stats->noise_p99 = errors[k];
    }
    stats->threads = pool.size();
    stats->seconds = seconds_since(start);
  }
  return layers;
}

// Members in construction order: each refers to the ones before it.
struct SurfaceTracer::State {
  State(const Scene& scene, const GoldRenderSettings& s, unsigned threads)
      : settings(s),
        pool(threads),
        device(pool.size()),
        geometry(device, scene),
        textures(scene),
        lights(scene, geometry, textures, settings.sample_emissive_meshes),
        tracer(scene, geometry, textures, lights, settings) {}

  GoldRenderSettings settings;
  ThreadPool pool;
  EmbreeDevice device;
  EmbreeScene geometry;
  TextureSet textures;
  LightSet lights;
  PathTracer tracer;
};

SurfaceTracer::SurfaceTracer(const Scene& scene, const GoldRenderSettings& settings, unsigned threads) {
  validate_path_settings(settings);
  state_ = std::make_unique<State>(scene, settings, threads);
}

SurfaceTracer::~SurfaceTracer() = default;

void SurfaceTracer::parallel_for(size_t count, const std::function<void(size_t)>& body) {
  state_->pool.parallel_for(0, count, [&](size_t i) {
    const FastFloatMode float_mode;
    body(i);
  });
}

SurfaceRadiance SurfaceTracer::radiance(int object, int triangle, glm::vec2 barycentrics, glm::vec3 eye,
                                        PathSample& u) const {
  const SurfacePoint point = state_->geometry.surface_point(object, triangle, barycentrics.x, barycentrics.y);
  const glm::vec3 to_eye = eye - point.position;
  // An eye on the surface itself has no direction to it; the normal is the view that sees the point.
  const float distance = glm::length(to_eye);
  const glm::vec3 wo = distance > 0.0f ? to_eye / distance : point.geometric_normal;
  RayCounts counts;
  SampleRadiance out;
  out.object = object;
  state_->tracer.trace_from(point, wo, u, counts, out);
  if (!finite(out.diffuse) || !finite(out.specular)) return {};
  return {out.diffuse, out.specular};
}

}  // namespace rayfold
