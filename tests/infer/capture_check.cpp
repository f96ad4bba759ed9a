#include "tests/infer/capture_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>

namespace rayfold::test {

uint32_t capture_texture_seed() {
  const char* env = std::getenv("RAYFOLD_CAPTURE_SEED");
  if (!env || !*env) return kDefaultCaptureSeed;
  if (std::string(env) == "random") return static_cast<uint32_t>(std::random_device{}());
  return static_cast<uint32_t>(std::stoul(env));
}

CaptureCheck check_capture(TexelIdCapture& capture, const Scene& scene, const CaptureRequest& request,
                           const RenderingMatrix& A) {
  CaptureCheck check;
  check.smallest_weight = A.weight.empty() ? 0.0f : *std::min_element(A.weight.begin(), A.weight.end());
  for (size_t r = 0; r < A.rows(); ++r) {
    double sum = 0;
    for (uint32_t e = A.row_start[r]; e < A.row_start[r + 1]; ++e) sum += A.weight[e];
    check.worst_weight_sum_error = std::max(check.worst_weight_sum_error, std::abs(sum - 1.0));
  }

  check.seed = capture_texture_seed();
  std::mt19937 rng(check.seed);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  std::vector<glm::vec4> x(A.texels.texel_count());
  for (auto& t : x) t = {uniform(rng), uniform(rng), uniform(rng), uniform(rng)};
  const RenderAgreement agreement = compare_render(A, x, capture.render_textured(scene, scene.cameras[0], request, x));
  check.worst_abs_error = agreement.worst_abs_error;
  check.stray_pixels = agreement.stray_pixels;
  return check;
}

RenderAgreement compare_render(const RenderingMatrix& A, std::span<const glm::vec4> x, const Image& rendered) {
  RenderAgreement agreement;
  std::vector<bool> is_row(rendered.pixel_count(), false);
  for (int channel = 0; channel < 4; ++channel) {
    std::vector<float> xc(x.size());
    for (size_t i = 0; i < x.size(); ++i) xc[i] = x[i][channel];
    const std::vector<float> b = A.multiply(xc);
    for (size_t r = 0; r < A.rows(); ++r) {
      is_row[A.row_pixel[r]] = true;
      agreement.worst_abs_error =
          std::max(agreement.worst_abs_error, std::abs(double(rendered.pixels()[A.row_pixel[r]][channel]) - b[r]));
    }
  }
  for (size_t p = 0; p < is_row.size(); ++p)
    if (!is_row[p] && rendered.pixels()[p] != glm::vec4(0.0f)) ++agreement.stray_pixels;
  return agreement;
}

void expect_conformant_capture(TexelIdCapture& capture, const Scene& scene, const CaptureRequest& request,
                               const RenderingMatrix& A) {
  const CaptureCheck check = check_capture(capture, scene, request, A);
  SCOPED_TRACE("texture seed " + std::to_string(check.seed));
  std::printf("texture seed %u\n", check.seed);
  EXPECT_GT(check.smallest_weight, 0.0f);
  EXPECT_LT(check.worst_weight_sum_error, 1e-5);
  testing::Test::RecordProperty("max_abs_error", fmt::format("{:.3g}", check.worst_abs_error));
  EXPECT_LE(check.worst_abs_error, 1e-4);
  // Every pixel the object covers is a row, and no other pixel is.
  EXPECT_EQ(check.stray_pixels, 0);
}

void expect_same_rows(const RenderingMatrix& a, const RenderingMatrix& b) {
  EXPECT_EQ(a.row_pixel, b.row_pixel);
  EXPECT_EQ(a.row_start, b.row_start);
  EXPECT_EQ(a.column, b.column);
  EXPECT_EQ(a.weight, b.weight);
}

}  // namespace rayfold::test
