#include "engine/image/pixel_filter.h"

#include <algorithm>
#include <cmath>

namespace rayfold {
namespace {

double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

double normal_quantile(double p) {
  double lo = -12.0, hi = 12.0;  // bisection: exact to double rounding, run only to fill the table
  for (int i = 0; i < 80; ++i) {
    const double mid = 0.5 * (lo + hi);
    (normal_cdf(mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

PixelFilter::PixelFilter(float sigma, float radius) : sigma_(sigma), radius_(radius) {
  const double a = normal_cdf(-radius / sigma), b = normal_cdf(radius / sigma);
  for (int i = 0; i <= kTable; ++i) {
    const double p = a + (b - a) * i / kTable;
    quantile_[i] = static_cast<float>(std::clamp(normal_quantile(p) * sigma, -double(radius), double(radius)));
  }
}

float PixelFilter::weight_1d(float x) const {
  if (std::abs(x) > radius_) return 0.0f;
  return std::exp(-0.5f * x * x / (sigma_ * sigma_));
}

float PixelFilter::sample_axis(float u) const {
  const float t = std::clamp(u, 0.0f, 1.0f) * kTable;
  const int i = std::min(static_cast<int>(t), kTable - 1);
  const float f = t - static_cast<float>(i);
  return quantile_[i] + f * (quantile_[i + 1] - quantile_[i]);
}

glm::vec2 PixelFilter::sample(glm::vec2 u) const { return {sample_axis(u.x), sample_axis(u.y)}; }

}  // namespace rayfold
