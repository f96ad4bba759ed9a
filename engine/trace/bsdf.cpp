#include "engine/trace/bsdf.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace rayfold {

float luminance(glm::vec3 rgb) { return 0.2126f * rgb.r + 0.7152f * rgb.g + 0.0722f * rgb.b; }

float fresnel_dielectric(float cos_theta_i, float eta) {
  cos_theta_i = std::clamp(cos_theta_i, -1.0f, 1.0f);
  if (cos_theta_i < 0.0f) {  // arriving from the other side: swap the media
    eta = 1.0f / eta;
    cos_theta_i = -cos_theta_i;
  }
  const float sin2_theta_i = 1.0f - cos_theta_i * cos_theta_i;
  const float sin2_theta_t = sin2_theta_i / (eta * eta);
  if (sin2_theta_t >= 1.0f) return 1.0f;
  const float cos_theta_t = std::sqrt(std::max(0.0f, 1.0f - sin2_theta_t));
  const float r_parallel = (eta * cos_theta_i - cos_theta_t) / (eta * cos_theta_i + cos_theta_t);
  const float r_perpendicular = (cos_theta_i - eta * cos_theta_t) / (cos_theta_i + eta * cos_theta_t);
  return 0.5f * (r_parallel * r_parallel + r_perpendicular * r_perpendicular);
}

glm::vec3 fresnel_schlick(glm::vec3 f0, glm::vec3 f90, float cos_theta) {
  const float m = std::clamp(1.0f - cos_theta, 0.0f, 1.0f);
  const float m2 = m * m;
  return f0 + (f90 - f0) * (m2 * m2 * m);
}

float ggx_d(glm::vec3 h, float alpha) {
  const float cos2 = h.z * h.z;
  if (!(cos2 > 0.0f)) return 0.0f;
  // The tan² form stays accurate at tiny α, where cos²θ(α²−1)+1 cancels to nothing in float.
  const float tan2 = (h.x * h.x + h.y * h.y) / cos2;
  const float e = 1.0f + tan2 / (alpha * alpha);
  return 1.0f / (kPi * alpha * alpha * cos2 * cos2 * e * e);
}

float ggx_lambda(glm::vec3 w, float alpha) {
  const float cos2 = w.z * w.z;
  if (!(cos2 > 0.0f)) return std::numeric_limits<float>::infinity();
  const float tan2 = (w.x * w.x + w.y * w.y) / cos2;
  return 0.5f * (std::sqrt(1.0f + alpha * alpha * tan2) - 1.0f);
}

float ggx_g1(glm::vec3 w, float alpha) { return 1.0f / (1.0f + ggx_lambda(w, alpha)); }

float ggx_g2(glm::vec3 wo, glm::vec3 wi, float alpha) {
  return 1.0f / (1.0f + ggx_lambda(wo, alpha) + ggx_lambda(wi, alpha));
}

glm::vec3 ggx_sample_visible_normal(glm::vec3 wo, float alpha, glm::vec2 u) {
  // Stretch to the hemisphere configuration, sample the projected disk, unstretch.
  const glm::vec3 vh = glm::normalize(glm::vec3(alpha * wo.x, alpha * wo.y, wo.z));
  const float length2 = vh.x * vh.x + vh.y * vh.y;
  const glm::vec3 t1 = length2 > 0.0f ? glm::vec3(-vh.y, vh.x, 0.0f) / std::sqrt(length2) : glm::vec3(1.0f, 0.0f, 0.0f);
  const glm::vec3 t2 = glm::cross(vh, t1);
  const float r = std::sqrt(u.x);
  const float phi = 2.0f * kPi * u.y;
  const float p1 = r * std::cos(phi);
  float p2 = r * std::sin(phi);
  const float s = 0.5f * (1.0f + vh.z);
  p2 = (1.0f - s) * std::sqrt(std::max(0.0f, 1.0f - p1 * p1)) + s * p2;
  const glm::vec3 nh = p1 * t1 + p2 * t2 + std::sqrt(std::max(0.0f, 1.0f - p1 * p1 - p2 * p2)) * vh;
  return glm::normalize(glm::vec3(alpha * nh.x, alpha * nh.y, std::max(1e-6f, nh.z)));
}

Bsdf::Bsdf(const MaterialPoint& material, const SurfacePoint& point, glm::vec3 wo) {
  front_side_ = glm::dot(wo, point.geometric_normal) >= 0.0f;
  ng_ = front_side_ ? point.geometric_normal : -point.geometric_normal;
  glm::vec3 ns = glm::dot(point.shading_normal, ng_) < 0.0f ? -point.shading_normal : point.shading_normal;
  // At silhouettes of smooth-shaded meshes the interpolated normal can face away from the
  // viewer; the geometric normal is then the better guess than a black pixel.
  if (glm::dot(wo, ns) < 1e-4f) ns = ng_;
  frame_ = Frame::from_z(ns);
  wo_local_ = frame_.to_local(wo);

  base_ = glm::clamp(material.base_color, 0.0f, 1.0f);
  metallic_ = std::clamp(material.metallic, 0.0f, 1.0f);
  const float transmission = std::clamp(material.transmission, 0.0f, 1.0f);
  const float roughness = std::clamp(material.roughness, 0.0f, 1.0f);
  dielectric_weight_ = (1.0f - metallic_) * (1.0f - transmission);
  transmission_weight_ = (1.0f - metallic_) * transmission;
  diffuse_ = base_ * dielectric_weight_;
  const float ior = std::max(material.ior, 1.0f);
  const float r0 = (ior - 1.0f) / (ior + 1.0f);
  f0_dielectric_ = r0 * r0;
  f90_dielectric_ = std::min(1.0f, 50.0f * f0_dielectric_);
  eta_ = front_side_ ? ior : 1.0f / ior;
  mirror_ = roughness < kMirrorRoughness;
  alpha_ = std::max(roughness * roughness, kMirrorRoughness * kMirrorRoughness);

  const float cos_o = wo_local_.z;
  if (!(cos_o > 0.0f)) return;  // grazing to rounding: absorbed
  const float e_diffuse = luminance(diffuse_) * (1.0f - dielectric_fresnel_schlick(cos_o));
  const float e_reflection = luminance(reflection_fresnel(cos_o));
  float e_transmission = 0.0f;
  if (transmission_weight_ > 0.0f) {
    const float f = fresnel_dielectric(cos_o, eta_);
    e_transmission = transmission_weight_ * (f + (1.0f - f) * std::max(luminance(base_), 0.0f));
  }
  const float total = e_diffuse + e_reflection + e_transmission;
  if (!(total > 0.0f)) return;
  p_diffuse_ = e_diffuse / total;
  p_reflection_ = e_reflection / total;
  p_transmission_ = e_transmission / total;
}

float Bsdf::dielectric_fresnel_schlick(float cos_theta) const {
  const float m = std::clamp(1.0f - cos_theta, 0.0f, 1.0f);
  const float m2 = m * m;
  return f0_dielectric_ + (f90_dielectric_ - f0_dielectric_) * (m2 * m2 * m);
}

glm::vec3 Bsdf::reflection_fresnel(float cos_theta) const {
  glm::vec3 f(dielectric_weight_ * dielectric_fresnel_schlick(cos_theta));
  if (metallic_ > 0.0f) f += metallic_ * fresnel_schlick(base_, glm::vec3(1.0f), cos_theta);
  return f;
}

BsdfValue Bsdf::eval_local(glm::vec3 wo, glm::vec3 wi, float* pdf) const {
  BsdfValue f;
  if (pdf) *pdf = 0.0f;
  if (!(wo.z > 0.0f)) return f;
  if (rough_transmission()) add_rough_dielectric(wo, wi, f, pdf);
  if (!(wi.z > 0.0f)) return f;
  const glm::vec3 h = glm::normalize(wo + wi);
  const float wo_dot_h = std::max(0.0f, glm::dot(wo, h));
  if (p_diffuse_ > 0.0f) {
    f.diffuse = diffuse_ * (kInvPi * (1.0f - dielectric_fresnel_schlick(wo_dot_h)));
    if (pdf) *pdf += p_diffuse_ * cosine_hemisphere_pdf(wi.z);
  }
  if (p_reflection_ > 0.0f && !mirror_) {
    const float d = ggx_d(h, alpha_);
    const float lambda_o = ggx_lambda(wo, alpha_);
    f.specular = reflection_fresnel(wo_dot_h) * (d / ((1.0f + lambda_o + ggx_lambda(wi, alpha_)) * 4.0f * wo.z * wi.z));
    // Visible-normal density D·G1(wo)·(wo·h)/cos θo, times the reflection Jacobian 1/(4 wo·h).
    if (pdf) *pdf += p_reflection_ * d / ((1.0f + lambda_o) * 4.0f * wo.z);
  }
  return f;
}

BsdfValue Bsdf::eval(glm::vec3 wi, float* pdf) const {
  // A direction below the geometric surface would leak light through it, unless the surface
  // transmits; then the shading frame must agree on the side, or the lobes would swap.
  const glm::vec3 local = frame_.to_local(wi);
  const bool below = !(glm::dot(wi, ng_) > 0.0f);
  if (below && !(rough_transmission() && local.z < 0.0f)) {
    if (pdf) *pdf = 0.0f;
    return {};
  }
  if (!below && !(local.z > 0.0f)) {
    if (pdf) *pdf = 0.0f;
    return {};
  }
  return eval_local(wo_local_, local, pdf);
}

// The rough dielectric (Walter et al. 2007, in pbrt-v4's form): GGX microfacets that reflect
// with the exact Fresnel F(wo·h) and refract the rest, tinted by the base colour, with the 1/η²
// of radiance entering the denser medium. Sampled by the visible normal, then reflect with
// probability F, so the density of wi is the visible-normal density times F or 1 − F and the
// Jacobian of the reflected or refracted direction.
void Bsdf::add_rough_dielectric(glm::vec3 wo, glm::vec3 wi, BsdfValue& f, float* pdf) const {
  if (wi.z == 0.0f) return;
  const bool reflect = wi.z > 0.0f;
  // The generalized half vector, on wo's side.
  glm::vec3 h = reflect ? wo + wi : wo + wi * eta_;
  if (!(glm::dot(h, h) > 0.0f)) return;
  h = glm::normalize(h);
  if (h.z < 0.0f) h = -h;
  const float wo_h = glm::dot(wo, h), wi_h = glm::dot(wi, h);
  // Back-facing microfacets: wi must lie on its own side of the microsurface.
  if (!(wo_h > 0.0f) || (reflect ? !(wi_h > 0.0f) : !(wi_h < 0.0f))) return;
  const float F = fresnel_dielectric(wo_h, eta_);
  const float d = ggx_d(h, alpha_);
  const float g = ggx_g2(wo, glm::vec3(wi.x, wi.y, std::abs(wi.z)), alpha_);
  const float visible = ggx_g1(wo, alpha_) * d * wo_h / wo.z;  // density of h seen from wo
  if (reflect) {
    f.specular += glm::vec3(transmission_weight_ * F * d * g / (4.0f * wo.z * wi.z));
    if (pdf) *pdf += p_transmission_ * F * visible / (4.0f * wo_h);
    return;
  }
  const float denom = wi_h + wo_h / eta_;
  const float jacobian = std::abs(wi_h) / (denom * denom);  // dω_h / dω_i
  const float value = (1.0f - F) * d * g * std::abs(wi_h * wo_h) / (wo.z * std::abs(wi.z) * denom * denom);
  f.specular += base_ * (transmission_weight_ * value / (eta_ * eta_));
  if (pdf) *pdf += p_transmission_ * (1.0f - F) * visible * jacobian;
}

BsdfValue Bsdf::eval(glm::vec3 wi) const { return eval(wi, nullptr); }

float Bsdf::pdf(glm::vec3 wi) const {
  float p = 0.0f;
  eval(wi, &p);
  return p;
}

std::optional<glm::vec3> Bsdf::sample_reflection(glm::vec2 u) const {
  const glm::vec3 wo = wo_local_;
  if (!(wo.z > 0.0f)) return std::nullopt;
  glm::vec3 wi(-wo.x, -wo.y, wo.z);
  if (!mirror_) {
    const glm::vec3 h = ggx_sample_visible_normal(wo, alpha_, u);
    wi = 2.0f * glm::dot(wo, h) * h - wo;
    if (!(wi.z > 0.0f)) return std::nullopt;
  }
  const glm::vec3 world = frame_.to_world(wi);
  if (!(glm::dot(world, ng_) > 0.0f)) return std::nullopt;
  return world;
}

std::optional<BsdfSample> Bsdf::sample(float u_lobe, glm::vec2 u) const {
  if (is_black()) return std::nullopt;
  const glm::vec3 wo = wo_local_;
  BsdfSample s;
  if (u_lobe < p_diffuse_ + p_reflection_) {
    const bool diffuse = u_lobe < p_diffuse_;
    if (!diffuse && mirror_) {
      s.wi = frame_.to_world(glm::vec3(-wo.x, -wo.y, wo.z));
      if (!(glm::dot(s.wi, ng_) > 0.0f)) return std::nullopt;
      s.weight_specular = reflection_fresnel(wo.z) / p_reflection_;
      s.delta = true;
      return s;
    }
    glm::vec3 wi;
    if (diffuse) {
      wi = sample_cosine_hemisphere(u);
    } else {
      const glm::vec3 h = ggx_sample_visible_normal(wo, alpha_, u);
      wi = 2.0f * glm::dot(wo, h) * h - wo;
    }
    if (!(wi.z > 0.0f)) return std::nullopt;
    s.wi = frame_.to_world(wi);
    if (!(glm::dot(s.wi, ng_) > 0.0f)) return std::nullopt;
    // One-sample estimator over the mixture of non-delta lobes: whichever lobe proposed wi,
    // the weight is f_total/pdf_mixture, and its parts keep their family.
    const BsdfValue f = eval_local(wo, wi, &s.pdf);
    if (!(s.pdf > 0.0f)) return std::nullopt;
    s.lobe_width = diffuse ? 1.0f : alpha_;
    s.weight_diffuse = f.diffuse * (wi.z / s.pdf);
    s.weight_specular = f.specular * (wi.z / s.pdf);
    return s;
  }

  const float u_choice = std::min((u_lobe - p_diffuse_ - p_reflection_) / p_transmission_, 0x1.fffffep-1f);
  if (rough_transmission()) {
    // A visible microfacet normal, then reflection with probability F(wo·h), else refraction
    // through it; the weight is that of the whole mixture, as for the other non-delta lobes.
    const glm::vec3 h = ggx_sample_visible_normal(wo, alpha_, u);
    const float wo_h = glm::dot(wo, h);
    if (!(wo_h > 0.0f)) return std::nullopt;
    glm::vec3 wi;
    if (u_choice < fresnel_dielectric(wo_h, eta_)) {
      wi = 2.0f * wo_h * h - wo;
      if (!(wi.z > 0.0f)) return std::nullopt;
    } else {
      const float sin2_t = std::max(0.0f, 1.0f - wo_h * wo_h) / (eta_ * eta_);
      if (sin2_t >= 1.0f) return std::nullopt;
      wi = -wo / eta_ + (wo_h / eta_ - std::sqrt(1.0f - sin2_t)) * h;
      if (!(wi.z < 0.0f)) return std::nullopt;
      s.transmitted = true;
      s.eta = eta_;
    }
    wi = glm::normalize(wi);
    s.wi = frame_.to_world(wi);
    if ((glm::dot(s.wi, ng_) > 0.0f) == s.transmitted) return std::nullopt;
    const BsdfValue f = eval_local(wo, wi, &s.pdf);
    if (!(s.pdf > 0.0f)) return std::nullopt;
    s.lobe_width = alpha_;
    s.weight_diffuse = f.diffuse * (std::abs(wi.z) / s.pdf);
    s.weight_specular = f.specular * (std::abs(wi.z) / s.pdf);
    return s;
  }

  // Smooth dielectric: reflect with probability F, so both outcomes carry weight 1 (times the
  // tint and the radiance scaling of refraction).
  const float f = fresnel_dielectric(wo.z, eta_);
  s.delta = true;
  if (u_choice < f) {
    s.wi = frame_.to_world(glm::vec3(-wo.x, -wo.y, wo.z));
    if (!(glm::dot(s.wi, ng_) > 0.0f)) return std::nullopt;
    s.weight_specular = glm::vec3(transmission_weight_ / p_transmission_);
    return s;
  }
  const float sin2_t = std::max(0.0f, 1.0f - wo.z * wo.z) / (eta_ * eta_);
  if (sin2_t >= 1.0f) return std::nullopt;  // unreachable: F = 1 under total internal reflection
  const float cos_t = std::sqrt(1.0f - sin2_t);
  const glm::vec3 wt = -wo / eta_ + glm::vec3(0.0f, 0.0f, wo.z / eta_ - cos_t);
  s.wi = frame_.to_world(glm::normalize(wt));
  if (!(glm::dot(s.wi, ng_) < 0.0f)) return std::nullopt;
  // Radiance is η² denser inside the denser medium; pbrt's 1/η² for camera paths.
  s.weight_specular = base_ * (transmission_weight_ / (p_transmission_ * eta_ * eta_));
  s.transmitted = true;
  s.eta = eta_;
  return s;
}

}  // namespace rayfold
