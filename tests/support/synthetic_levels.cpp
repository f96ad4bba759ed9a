#include "tests/support/synthetic_levels.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace rayfold::codec::test {

LevelImage smooth_textured(uint32_t w, uint32_t h, uint32_t seed) {
  LevelImage image(w, h);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> noise(-0.02f, 0.02f);
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      const float u = float(x) / float(std::max(w, 2u)), v = float(y) / float(std::max(h, 2u));
      const float base =
          0.5f + 0.2f * std::sin(6.0f * u + 1.0f) * std::cos(5.0f * v) + 0.08f * std::sin(40.0f * u + 30.0f * v);
      const float edge = (u > 0.3f && u < 0.6f && v > 0.25f) ? 0.15f : (u + v > 1.4f ? -0.2f : 0.0f);
      for (int c = 0; c < 3; ++c) {
        const float tint = 0.9f + 0.1f * float(c) * std::sin(3.0f * u + float(c));
        image.at(x, y, c) = std::clamp(tint * (base + edge) + noise(rng), 0.0f, 1.0f);
      }
    }
  return image;
}

LevelImage signed_residual(uint32_t w, uint32_t h, uint32_t seed) {
  LevelImage image(w, h);
  std::mt19937 rng(seed);
  std::normal_distribution<float> small(0.0f, 0.01f);
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      const float u = float(x) / float(std::max(w, 2u)), v = float(y) / float(std::max(h, 2u));
      const float ridge = std::fabs(u - 0.5f - 0.2f * std::sin(7.0f * v)) < 0.02f ? 0.6f : 0.0f;
      const float wave = 0.05f * std::sin(60.0f * u) * std::sin(45.0f * v);
      for (int c = 0; c < 3; ++c)
        image.at(x, y, c) = std::clamp((c == 1 ? -ridge : ridge) + wave + small(rng), -1.0f, 1.0f);
    }
  return image;
}

}  // namespace rayfold::codec::test
