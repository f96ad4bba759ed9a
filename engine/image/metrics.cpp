#include "engine/image/metrics.h"

#include <cmath>
#include <limits>

#include "engine/core/error.h"

namespace rayfold {
namespace {

void check_same_size(const Image& a, const Image& b, const char* what) {
  if (a.width() != b.width() || a.height() != b.height())
    throw bad_input("cannot compare images of different sizes: {} is {}x{}, expected {}x{}", what, b.width(),
                    b.height(), a.width(), a.height());
}

double squared_rgb_error(const glm::vec4& a, const glm::vec4& b) {
  const double dr = static_cast<double>(a.r) - static_cast<double>(b.r);
  const double dg = static_cast<double>(a.g) - static_cast<double>(b.g);
  const double db = static_cast<double>(a.b) - static_cast<double>(b.b);
  return dr * dr + dg * dg + db * db;
}

// Sums weight(i)·error(i) over pixels and divides by 3·sum(weight), refusing an empty sum
// rather than reporting a perfect score for nothing compared.
template <typename Weight>
double weighted_mean_error(const Image& a, const Image& b, Weight&& weight) {
  const auto pa = a.pixels();
  const auto pb = b.pixels();
  double error_sum = 0.0;
  double weight_sum = 0.0;
  for (size_t i = 0; i < pa.size(); ++i) {
    const double w = weight(i);
    if (w <= 0.0) continue;
    error_sum += w * squared_rgb_error(pa[i], pb[i]);
    weight_sum += w;
  }
  if (!(weight_sum > 0.0)) throw bad_input("MSE over no pixels: the image is empty or no pixel has weight");
  return error_sum / (3.0 * weight_sum);
}

}  // namespace

double mse(const Image& a, const Image& b) {
  check_same_size(a, b, "the second image");
  return weighted_mean_error(a, b, [](size_t) { return 1.0; });
}

double weighted_mse(const Image& a, const Image& b, const Image& weights) {
  check_same_size(a, b, "the second image");
  check_same_size(a, weights, "the weight image");
  const auto pw = weights.pixels();
  return weighted_mean_error(a, b, [&](size_t i) { return static_cast<double>(pw[i].a); });
}

double masked_mse(const Image& a, const Image& b, const Image& coverage, float coverage_threshold) {
  check_same_size(a, b, "the second image");
  check_same_size(a, coverage, "the coverage image");
  const auto pc = coverage.pixels();
  return weighted_mean_error(a, b, [&](size_t i) { return pc[i].a >= coverage_threshold ? 1.0 : 0.0; });
}

// peak²·1 / mse is exactly peak² / mse, so both forms share one formula.
double psnr_db(double mse, double peak) { return pooled_psnr_db(mse, 1.0, peak); }

double pooled_psnr_db(double squared_error, double values, double peak) {
  if (squared_error == 0.0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(peak * peak * values / squared_error);
}

double psnr_db(const Image& a, const Image& b, double peak) { return psnr_db(mse(a, b), peak); }

}  // namespace rayfold
