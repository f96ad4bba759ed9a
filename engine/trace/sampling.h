#pragma once
// Random numbers and the warps that turn them into directions and points (pbrt-v4 style).
// A camera sample's numbers are a function of (seed, pixel, sample index) alone, so what a pixel
// gets never depends on which thread rendered it or in which order.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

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

// Owen-scrambled Sobol points (Burley, "Practical Hash-based Owen Scrambling", JCGT 2020), four
// dimensions at a time: a group is the sample's index, shuffled, into a 4D Sobol sequence
// scrambled by the group's own seed. Any power-of-two prefix of a pixel's samples is a
// (0, m, 2)-net in a group's first two dimensions (one point in every elementary interval) and
// stratified in each dimension alone, so what a group drives converges faster than with
// independent random numbers, and a prefix (where adaptive sampling stops) is as even as a whole
// pixel. Groups decorrelate by their seeds.
namespace sobol {

// Generator matrices of Sobol's first four dimensions as direction numbers: van der Corput, then
// Joe and Kuo's primitive polynomials x + 1, x² + x + 1 and x³ + x + 1 with their initial numbers
// (new-joe-kuo-6.21201), by the Bratley–Fox recurrence.
struct Directions {
  uint32_t v[4][32];
};
constexpr Directions make_directions() {
  Directions d{};
  for (int k = 0; k < 32; ++k) d.v[0][k] = 1u << (31 - k);
  struct Polynomial {
    int degree;
    uint32_t coefficients;  // a: the inner coefficients, highest first
    uint32_t initial[3];    // m_1 … m_degree
  };
  constexpr Polynomial polynomials[3] = {{1, 0, {1, 0, 0}}, {2, 1, {1, 3, 0}}, {3, 1, {1, 3, 1}}};
  for (int j = 0; j < 3; ++j) {
    const Polynomial& p = polynomials[j];
    uint32_t* v = d.v[j + 1];
    for (int k = 0; k < p.degree; ++k) v[k] = p.initial[k] << (31 - k);
    for (int k = p.degree; k < 32; ++k) {
      uint32_t x = v[k - p.degree] ^ (v[k - p.degree] >> p.degree);
      for (int i = 1; i < p.degree; ++i)
        if ((p.coefficients >> (p.degree - 1 - i)) & 1u) x ^= v[k - i];
      v[k] = x;
    }
  }
  return d;
}

inline uint32_t reverse_bits(uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  return __builtin_bswap32(x);
}

// The direction numbers bit-reversed: a point then comes out reversed, the order the scramble
// works in, which saves a reversal per dimension.
constexpr Directions make_reversed_directions() {
  Directions d = make_directions();
  for (auto& dimension : d.v)
    for (uint32_t& v : dimension) {
      uint32_t r = 0;
      for (int b = 0; b < 32; ++b) r |= ((v >> b) & 1u) << (31 - b);
      v = r;
    }
  return d;
}
inline constexpr Directions kReversedDirections = make_reversed_directions();

// Laine and Karras's hash with Burley's constants, on a bit-reversed value: each output bit depends
// only on the input bits below it, the nested structure of Owen's scrambling.
inline uint32_t laine_karras(uint32_t x, uint32_t seed) {
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return x;
}

// Nested uniform (Owen) scrambling of x.
inline uint32_t owen_scramble(uint32_t x, uint32_t seed) { return reverse_bits(laine_karras(reverse_bits(x), seed)); }

// The four dimensions of the index-th Sobol point, Owen-scrambled by seeds[d].
inline void scrambled_point(uint32_t index, const uint32_t seeds[4], uint32_t out[4]) {
  uint32_t x[4] = {0, 0, 0, 0};
  for (; index != 0; index &= index - 1) {
    const int bit = __builtin_ctz(index);
    for (int d = 0; d < 4; ++d) x[d] ^= kReversedDirections.v[d][bit];
  }
  for (int d = 0; d < 4; ++d) out[d] = reverse_bits(laine_karras(x[d], seeds[d]));
}

// 32 bits to [0, 1): the top 24, so the value is exact and never 1.
inline float to_unit(uint32_t x) { return static_cast<float>(x >> 8) * 0x1p-24f; }

}  // namespace sobol

// The random numbers of one camera sample (or texel subsample): sample `index` of the pixel whose
// sequence `key` selects. The dimensions that matter most are Owen-scrambled Sobol points, four
// per group: group 0 places the sample in the pixel (x, y) and picks the first vertex's lobe and
// light (z, w); groups 1 and 2 are the first two vertices' BSDF directions and light samples.
// The rest — deeper vertices, Russian roulette — come from a PCG32 stream of the sample, where a
// Sobol group would cost more (~80 ns each) than its stratification gains.
class PathSample {
 public:
  PathSample(uint64_t key, uint32_t index) : key_(key), index_(index), first_(group(0)), rng_(mix64(key ^ index)) {}

  // Group 0: the position in the pixel (or texel) and the first vertex's lobe and light choice.
  const glm::vec4& first() const { return first_; }
  glm::vec4 group(uint32_t g) const {
    // Five seeds: the index's shuffle and each dimension's scramble.
    const uint64_t a = mix64(key_ ^ (uint64_t{g} * 0x9e3779b97f4a7c15ull)), b = mix64(a);
    const uint32_t shuffled = sobol::owen_scramble(index_, static_cast<uint32_t>(a) ^ static_cast<uint32_t>(b >> 32));
    const uint32_t seeds[4] = {static_cast<uint32_t>(a), static_cast<uint32_t>(a >> 32), static_cast<uint32_t>(b),
                               static_cast<uint32_t>(b >> 32) * 0x9e3779b9u};
    uint32_t bits[4];
    sobol::scrambled_point(shuffled, seeds, bits);
    return {sobol::to_unit(bits[0]), sobol::to_unit(bits[1]), sobol::to_unit(bits[2]), sobol::to_unit(bits[3])};
  }
  Rng& rng() { return rng_; }
  // Another sequence for the same sample index, independent of this one: for a second estimate
  // taken beside the path (a reflector's incident light), which must not reuse its dimensions.
  PathSample derived(uint64_t tag) const { return PathSample(mix64(key_ ^ mix64(tag)), index_); }

 private:
  uint64_t key_;
  uint32_t index_;
  glm::vec4 first_;
  Rng rng_;
};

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
