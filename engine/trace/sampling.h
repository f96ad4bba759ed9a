#pragma once
// Random numbers and the warps that turn them into directions and points (pbrt-v4 style).
// Every camera sample owns a PCG32 stream seeded by a hash of (seed, pixel, sample index), so
// what a pixel gets never depends on which thread rendered it or in which order.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace rayfold {

inline constexpr float kPi = std::numbers::pi_v<float>;
inline constexpr float kInvPi = std::numbers::inv_pi_v<float>;

// 64-bit finalizer (SplitMix64): spreads nearby inputs such as neighbouring pixel indices.
inline uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

inline uint64_t hash_sample(uint64_t seed, uint32_t x, uint32_t y, uint32_t sample) {
  return mix64(mix64(mix64(seed) ^ ((uint64_t{x} << 32) | y)) ^ sample);
}

// PCG32 (O'Neill, XSH-RR variant).
class Rng {
 public:
  explicit Rng(uint64_t seed, uint64_t stream = 0xda3e39cb94b95bdbull) : state_(0), increment_((stream << 1) | 1u) {
    next_u32();
    state_ += seed;
    next_u32();
  }

  uint32_t next_u32() {
    const uint64_t old = state_;
    state_ = old * 0x5851f42d4c957f2dull + increment_;
    const auto xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
    const auto rot = static_cast<uint32_t>(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((~rot + 1u) & 31u));
  }

  // Uniform in [0, 1): 24 random bits, so the result is exactly representable and never 1.
  float uniform() { return static_cast<float>(next_u32() >> 8) * 0x1p-24f; }
  glm::vec2 uniform2() {
    const float a = uniform();
    return {a, uniform()};
  }

 private:
  uint64_t state_;
  uint64_t increment_;
};

// The element at index i of a pseudo-random permutation of [0, n) chosen by `key` (Kensler,
// "Correlated Multi-Jittered Sampling", 2013): stratifies a dimension across a pixel's samples
// without storing a permutation. Every step is invertible on the low bits; values ≥ n are
// cycle-walked away.
inline uint32_t permutation_element(uint32_t i, uint32_t n, uint32_t key) {
  uint32_t w = n - 1;
  w |= w >> 1;
  w |= w >> 2;
  w |= w >> 4;
  w |= w >> 8;
  w |= w >> 16;
  do {
    i ^= key;
    i *= 0xe170893du;
    i ^= key >> 16;
    i ^= (i & w) >> 4;
    i ^= key >> 8;
    i *= 0x0929eb3fu;
    i ^= key >> 23;
    i ^= (i & w) >> 1;
    i *= 1u | key >> 27;
    i *= 0x6935fa69u;
    i ^= (i & w) >> 11;
    i *= 0x74dcb303u;
    i ^= (i & w) >> 2;
    i *= 0x9e501cc3u;
    i ^= (i & w) >> 2;
    i *= 0xc860a3dfu;
    i &= w;
    i ^= i >> 5;
  } while (i >= n);
  return (i + key) % n;
}

// A point in stratum `stratum` of an n×n grid over [0,1)², jittered by `jitter` ∈ [0,1)².
inline glm::vec2 stratified_2d(uint32_t stratum, uint32_t n, glm::vec2 jitter) {
  const float inv = 1.0f / static_cast<float>(n);
  const glm::vec2 cell(static_cast<float>(stratum % n), static_cast<float>(stratum / n));
  return glm::min((cell + jitter) * inv, glm::vec2(0x1.fffffep-1f));
}

// An orthonormal basis around a unit normal (Duff et al., "Building an Orthonormal Basis,
// Revisited", 2017): continuous everywhere, no branch on a reference axis.
struct Frame {
  glm::vec3 x, y, z;

  static Frame from_z(glm::vec3 n) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float b = n.x * n.y * a;
    return {{1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x}, {b, sign + n.y * n.y * a, -n.y}, n};
  }
  glm::vec3 to_local(glm::vec3 v) const { return {glm::dot(v, x), glm::dot(v, y), glm::dot(v, z)}; }
  glm::vec3 to_world(glm::vec3 v) const { return v.x * x + v.y * y + v.z * z; }
};

// Concentric mapping of the square to the unit disk (Shirley–Chiu): keeps strata compact.
inline glm::vec2 sample_uniform_disk_concentric(glm::vec2 u) {
  const glm::vec2 offset = 2.0f * u - glm::vec2(1.0f);
  if (offset.x == 0.0f && offset.y == 0.0f) return glm::vec2(0.0f);
  float r, theta;
  if (std::abs(offset.x) > std::abs(offset.y)) {
    r = offset.x;
    theta = 0.25f * kPi * (offset.y / offset.x);
  } else {
    r = offset.y;
    theta = 0.5f * kPi - 0.25f * kPi * (offset.x / offset.y);
  }
  return r * glm::vec2(std::cos(theta), std::sin(theta));
}

// Cosine-weighted directions about +z (Malley's method); pdf = cos θ / π.
inline glm::vec3 sample_cosine_hemisphere(glm::vec2 u) {
  const glm::vec2 d = sample_uniform_disk_concentric(u);
  const float z = std::sqrt(std::max(0.0f, 1.0f - d.x * d.x - d.y * d.y));
  return {d.x, d.y, z};
}
inline float cosine_hemisphere_pdf(float cos_theta) { return std::max(cos_theta, 0.0f) * kInvPi; }

// Uniform directions in the cone about +z with 1 − cos θmax = one_minus_cos_max (passed as
// that difference because it is tiny for small, distant lights and 1 − cos would cancel).
inline glm::vec3 sample_uniform_cone(glm::vec2 u, float one_minus_cos_max) {
  const float one_minus_cos = u.x * one_minus_cos_max;
  const float cos_theta = 1.0f - one_minus_cos;
  const float sin_theta = std::sqrt(std::max(0.0f, one_minus_cos * (2.0f - one_minus_cos)));
  const float phi = 2.0f * kPi * u.y;
  return {sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta};
}
inline float uniform_cone_pdf(float one_minus_cos_max) { return 1.0f / (2.0f * kPi * one_minus_cos_max); }

// Barycentrics (b1, b2) uniform over a triangle's area.
inline glm::vec2 sample_uniform_triangle(glm::vec2 u) {
  const float s = std::sqrt(u.x);
  return {1.0f - s, u.y * s};
}

// Veach's power heuristic (β = 2) for two strategies with one sample each.
inline float power_heuristic(float pdf_this, float pdf_other) {
  const float a = pdf_this * pdf_this, b = pdf_other * pdf_other;
  if (!(a > 0.0f)) return 0.0f;
  if (std::isinf(a)) return 1.0f;
  return a / (a + b);
}

// A discrete distribution over weights, sampled by inverting its CDF.
class DiscreteDistribution {
 public:
  DiscreteDistribution() = default;
  explicit DiscreteDistribution(std::span<const double> weights) {
    cdf_.resize(weights.size() + 1, 0.0);
    for (size_t i = 0; i < weights.size(); ++i) cdf_[i + 1] = cdf_[i] + std::max(weights[i], 0.0);
    total_ = cdf_.back();
  }

  bool empty() const { return !(total_ > 0.0); }
  size_t size() const { return cdf_.empty() ? 0 : cdf_.size() - 1; }
  float probability(size_t i) const { return empty() ? 0.0f : static_cast<float>((cdf_[i + 1] - cdf_[i]) / total_); }
  // The index whose CDF interval holds u ∈ [0,1); never one of weight 0.
  size_t sample(float u) const {
    const double target = static_cast<double>(u) * total_;
    auto it = std::upper_bound(cdf_.begin() + 1, cdf_.end(), target);
    size_t i = static_cast<size_t>(it - cdf_.begin()) - 1;
    i = std::min(i, size() - 1);
    while (i > 0 && cdf_[i + 1] == cdf_[i]) --i;  // u landed at the end: step back over empties
    return i;
  }

 private:
  std::vector<double> cdf_;
  double total_ = 0.0;
};

}  // namespace rayfold
