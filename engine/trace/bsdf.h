#pragma once
// The glTF metallic-roughness material as a BSDF, split into the two lobe families the gold
// layers need: DIFFUSE (Lambert) and SPECULAR (GGX or mirror reflection, smooth dielectric
// transmission). Lobes, per glTF's reference model:
//   diffuse       base·(1−metallic)(1−transmission)/π · (1 − F_dielectric(v·h))
//   reflection    GGX (Trowbridge–Reitz, α = roughness²) with Schlick Fresnel
//                 F = (1−metallic)(1−transmission)·F_dielectric + metallic·F_Schlick(base);
//                 a perfect mirror below roughness 0.01 (GGX is numerically degenerate there)
//   transmission  (1−metallic)·transmission · dielectric: exact Fresnel reflection, refraction
//                 tinted by base, total internal reflection; smooth below roughness 0.01, else
//                 GGX microfacet reflection and refraction (Walter et al. 2007)
// F_dielectric is Schlick from F0 = ((ior−1)/(ior+1))² (0.04 at ior 1.5) with F90 = min(1, 50·F0)
// as in Filament, so ior 1 gives a purely Lambertian material with no specular lobe at all.

#include <cmath>
#include <optional>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "engine/scene/scene.h"
#include "engine/trace/embree_scene.h"
#include "engine/trace/sampling.h"

namespace rayfold {

// Below this roughness the reflection lobe is a perfect mirror.
inline constexpr float kMirrorRoughness = 0.01f;

float luminance(glm::vec3 rgb);  // Rec. 709 weights

// Unpolarized Fresnel reflectance of a dielectric interface; cos_theta_i is the cosine on the
// incident side (negative: arriving from the other side), eta = η_transmitted / η_incident for a
// positive cosine. Total internal reflection gives 1.
float fresnel_dielectric(float cos_theta_i, float eta);
glm::vec3 fresnel_schlick(glm::vec3 f0, glm::vec3 f90, float cos_theta);

// Trowbridge–Reitz (GGX) microfacet distribution in a shading frame with normal +z.
float ggx_d(glm::vec3 h, float alpha);
float ggx_lambda(glm::vec3 w, float alpha);
float ggx_g1(glm::vec3 w, float alpha);
float ggx_g2(glm::vec3 wo, glm::vec3 wi, float alpha);  // height-correlated Smith
// A normal sampled from the distribution of normals visible from wo (Heitz 2018).
glm::vec3 ggx_sample_visible_normal(glm::vec3 wo, float alpha, glm::vec2 u);

// f values of the non-delta lobes, by family.
struct BsdfValue {
  glm::vec3 diffuse{0.0f};
  glm::vec3 specular{0.0f};
};

struct BsdfSample {
  glm::vec3 wi{0.0f};  // world, unit, away from the surface
  // f·|cos θi| / pdf, split by family: the path's throughput update.
  glm::vec3 weight_diffuse{0.0f};
  glm::vec3 weight_specular{0.0f};
  float pdf = 0.0f;  // solid-angle density over the non-delta lobes; 0 for a delta lobe
  bool delta = false;
  bool transmitted = false;  // wi is on the other side of the surface from wo
  float eta = 1.0f;          // η beyond over η before a refraction (1 otherwise), for Russian roulette
  // Angular width (radians) of the lobe that proposed wi: 1 for diffuse, α for GGX, 0 for a
  // delta; the tracer widens its texture-footprint cone by a fraction of it.
  float lobe_width = 0.0f;
};

// The material's parameters at a surface point, textures already applied.
struct MaterialPoint {
  glm::vec3 base_color{1.0f};  // linear
  float metallic = 1.0f;
  float roughness = 1.0f;
  float transmission = 0.0f;
  float ior = 1.5f;
};

class Bsdf {
 public:
  // wo: unit direction from the point toward the viewer.
  Bsdf(const MaterialPoint& material, const SurfacePoint& point, glm::vec3 wo);

  // Whether light sampling can help: some lobe is not a delta.
  bool has_non_delta() const { return p_diffuse_ > 0.0f || (p_reflection_ > 0.0f && !mirror_) || rough_transmission(); }
  // A smooth dielectric part: delta refraction, which a light sample cannot reach.
  bool smooth_transmission() const { return p_transmission_ > 0.0f && mirror_; }
  bool is_black() const { return !(p_diffuse_ + p_reflection_ + p_transmission_ > 0.0f); }
  // wo arrived on the glTF front side (outside a closed mesh).
  bool front_side() const { return front_side_; }
  // The geometric normal on wo's side, for offsetting rays off the surface.
  glm::vec3 normal_toward_wo() const { return ng_; }

  // |cos| between wi and the shading normal: the cosine of the rendering equation.
  float cos_theta(glm::vec3 wi) const { return std::abs(glm::dot(frame_.z, wi)); }
  BsdfValue eval(glm::vec3 wi) const;  // delta lobes contribute nothing here
  float pdf(glm::vec3 wi) const;       // what sample() gives for this wi over non-delta lobes
  // Both at once, sharing the half vector and the microfacet terms (light sampling needs both).
  BsdfValue eval(glm::vec3 wi, float* pdf) const;
  // u_lobe picks the lobe; u samples within it. nullopt: the sample is absorbed.
  std::optional<BsdfSample> sample(float u_lobe, glm::vec2 u) const;

  // The reflection lobe alone, for a reflector's environment-map layers (docs/layers.md,
  // version 2): its Fresnel reflectance toward the mirror direction, and a direction drawn from
  // it (the mirror direction itself below kMirrorRoughness; nullopt below the surface).
  glm::vec3 reflectance() const { return wo_local_.z > 0.0f ? reflection_fresnel(wo_local_.z) : glm::vec3(0.0f); }
  std::optional<glm::vec3> sample_reflection(glm::vec2 u) const;

 private:
  glm::vec3 reflection_fresnel(float cos_theta) const;
  float dielectric_fresnel_schlick(float cos_theta) const;
  BsdfValue eval_local(glm::vec3 wo, glm::vec3 wi, float* pdf) const;
  bool rough_transmission() const { return p_transmission_ > 0.0f && !mirror_; }
  void add_rough_dielectric(glm::vec3 wo, glm::vec3 wi, BsdfValue& f, float* pdf) const;

  Frame frame_;
  glm::vec3 ng_;        // geometric normal flipped to wo's side
  glm::vec3 wo_local_;  // in frame_
  bool front_side_ = true;

  glm::vec3 base_;
  glm::vec3 diffuse_;        // base·(1−metallic)(1−transmission)
  float dielectric_weight_;  // (1−metallic)(1−transmission)
  float metallic_;
  float transmission_weight_;  // (1−metallic)·transmission
  float f0_dielectric_, f90_dielectric_;
  float eta_;  // η beyond the surface over η on wo's side: ior entering from the front, 1/ior leaving
  float alpha_;
  bool mirror_;

  // Lobe selection probabilities (sum 1 unless black).
  float p_diffuse_ = 0.0f, p_reflection_ = 0.0f, p_transmission_ = 0.0f;
};

}  // namespace rayfold
