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

// Supersampled pixel q's centre is at (q + 0.5)/s in display units; display pixel P's at P + 0.5.
PixelFootprint pixel_footprint(int X, int Y, int s, const PixelFilter& filter) {
  const int reach = static_cast<int>(std::ceil(filter.radius() * s));
  PixelFootprint f{X * s + s / 2 - reach, Y * s + s / 2 - reach, 2 * reach + 1, {}, 0.0f};
  f.weight.resize(size_t(f.size) * f.size);
  for (int j = 0; j < f.size; ++j)
    for (int i = 0; i < f.size; ++i) {
      const float dx = (f.first_x + i + 0.5f) / s - (X + 0.5f), dy = (f.first_y + j + 0.5f) / s - (Y + 0.5f);
      const float w = filter.weight({dx, dy});
      f.weight[size_t(j) * f.size + i] = w;
      f.total += w;
    }
  return f;
}

Image filter_image_to_display(const Image& image, const std::vector<bool>& mask, const PixelFilter& filter, int s) {
  const int W = image.width() / s, H = image.height() / s;
  Image out(W, H);
  for (int Y = 0; Y < H; ++Y)
    for (int X = 0; X < W; ++X) {
      const PixelFootprint f = pixel_footprint(X, Y, s, filter);
      glm::dvec4 sum(0.0);
      double covered = 0;
      for (int j = 0; j < f.size; ++j)
        for (int i = 0; i < f.size; ++i) {
          const int qx = f.first_x + i, qy = f.first_y + j;
          if (qx < 0 || qy < 0 || qx >= image.width() || qy >= image.height()) continue;
          if (!mask[size_t(qy) * image.width() + qx]) continue;
          const double w = f.weight[size_t(j) * f.size + i];
          covered += w;
          sum += w * glm::dvec4(image.at(qx, qy));
        }
      out.at(X, Y) = covered > 0 ? glm::vec4(sum / covered) : glm::vec4(0.0f);
    }
  return out;
}

}  // namespace rayfold
