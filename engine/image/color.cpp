#include "engine/image/color.h"

#include <cassert>
#include <cmath>

namespace rayfold {
namespace {

template <typename F>
Image map_rgb(Image image, F&& f) {
  for (glm::vec4& p : image.pixels()) {
    p.r = f(p.r);
    p.g = f(p.g);
    p.b = f(p.b);
  }
  return image;
}

}  // namespace

float srgb_to_linear(float encoded) {
  // Evaluated in double so that a decode/encode round trip is exact to float precision.
  const double v = encoded;
  if (v <= 0.04045) return static_cast<float>(v / 12.92);
  return static_cast<float>(std::pow((v + 0.055) / 1.055, 2.4));
}

float linear_to_srgb(float linear) {
  const double v = linear;
  if (v <= 0.0031308) return static_cast<float>(v * 12.92);
  return static_cast<float>(1.055 * std::pow(v, 1.0 / 2.4) - 0.055);
}

float gamma_encode(float linear, float gamma) {
  assert(gamma > 0.0f);
  const double p = std::pow(std::abs(static_cast<double>(linear)), 1.0 / gamma);
  return static_cast<float>(std::copysign(p, static_cast<double>(linear)));
}

float gamma_decode(float encoded, float gamma) {
  assert(gamma > 0.0f);
  const double p = std::pow(std::abs(static_cast<double>(encoded)), static_cast<double>(gamma));
  return static_cast<float>(std::copysign(p, static_cast<double>(encoded)));
}

Image srgb_to_linear(Image encoded) {
  return map_rgb(std::move(encoded), [](float v) { return srgb_to_linear(v); });
}

Image linear_to_srgb(Image linear) {
  return map_rgb(std::move(linear), [](float v) { return linear_to_srgb(v); });
}

Image gamma_encode(Image linear, float gamma) {
  return map_rgb(std::move(linear), [gamma](float v) { return gamma_encode(v, gamma); });
}

Image gamma_decode(Image encoded, float gamma) {
  return map_rgb(std::move(encoded), [gamma](float v) { return gamma_decode(v, gamma); });
}

}  // namespace rayfold
