#include "engine/image/metrics.h"

#include <cmath>

#include <gtest/gtest.h>

#include "engine/core/error.h"

namespace rayfold {

TEST(Metrics, UniformDifferenceOfATenth) {
  const Image a(8, 4, glm::vec4(0.5f, 0.5f, 0.5f, 1.0f));
  const Image b(8, 4, glm::vec4(0.6f, 0.6f, 0.6f, 0.0f));  // alpha is not colour: ignored
  // 0.6f - 0.5f is not exactly 0.1, so the exact expectation is the float difference squared.
  const double d = static_cast<double>(0.6f) - static_cast<double>(0.5f);
  EXPECT_NEAR(mse(a, b), d * d, 1e-15);
  EXPECT_NEAR(mse(a, b), 0.01, 1e-8);
  EXPECT_NEAR(psnr_db(a, b), -10.0 * std::log10(d * d), 1e-9);
  EXPECT_NEAR(psnr_db(0.01), 20.0, 1e-9);
  EXPECT_NEAR(psnr_db(0.01, 2.0), 20.0 + 20.0 * std::log10(2.0), 1e-9);
}

TEST(Metrics, BinaryExactDifference) {
  // 0.125 is exact in binary: MSE 1/64, PSNR 10·log10(64).
  const Image a(5, 3, glm::vec4(0.25f));
  const Image b(5, 3, glm::vec4(0.375f));
  EXPECT_DOUBLE_EQ(mse(a, b), 1.0 / 64.0);
  EXPECT_NEAR(psnr_db(a, b), 18.061799739838872, 1e-9);
}

TEST(Metrics, ChannelsAndPixelsAverage) {
  Image a(2, 1, glm::vec4(0.0f));
  Image b(2, 1, glm::vec4(0.0f));
  b.at(0, 0) = glm::vec4(0.5f, 0.0f, 0.0f, 1.0f);  // one channel of one pixel off by 0.5
  EXPECT_DOUBLE_EQ(mse(a, b), 0.25 / 6.0);
}

TEST(Metrics, IdenticalImagesHaveInfinitePsnr) {
  const Image a(4, 4, glm::vec4(0.3f));
  EXPECT_EQ(mse(a, a), 0.0);
  EXPECT_TRUE(std::isinf(psnr_db(a, a)));
  EXPECT_GT(psnr_db(a, a), 0.0);
}

TEST(Metrics, WeightedAndMasked) {
  Image a(2, 1, glm::vec4(0.0f));
  Image b(2, 1, glm::vec4(0.0f));
  b.at(0, 0) = glm::vec4(0.5f, 0.5f, 0.5f, 1.0f);     // squared error 0.25 per channel
  b.at(1, 0) = glm::vec4(0.25f, 0.25f, 0.25f, 1.0f);  // 0.0625 per channel
  Image weights(2, 1, glm::vec4(0.0f));
  weights.at(0, 0).a = 0.25f;
  weights.at(1, 0).a = 0.75f;
  EXPECT_DOUBLE_EQ(weighted_mse(a, b, weights), 0.25 * 0.25 + 0.75 * 0.0625);
  EXPECT_DOUBLE_EQ(masked_mse(a, b, weights, 0.5f), 0.0625);  // only the second pixel counts
  EXPECT_DOUBLE_EQ(masked_mse(a, b, weights, 0.1f), (0.25 + 0.0625) / 2.0);
  EXPECT_THROW(masked_mse(a, b, weights, 0.9f), Error);  // nothing left to compare
}

TEST(Metrics, SizeMismatchIsAClearError) {
  const Image a(4, 3);
  const Image b(3, 4);
  try {
    (void)mse(a, b);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    EXPECT_NE(std::string(e.what()).find("3x4"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("4x3"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)weighted_mse(a, a, b), Error);
  EXPECT_THROW((void)mse(Image(), Image()), Error);
}

}  // namespace rayfold
