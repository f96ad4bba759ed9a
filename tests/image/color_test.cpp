#include "engine/image/color.h"

#include <cmath>

#include <gtest/gtest.h>

namespace rayfold {

TEST(Color, SrgbKnownValues) {
  EXPECT_EQ(linear_to_srgb(0.0f), 0.0f);
  EXPECT_EQ(srgb_to_linear(0.0f), 0.0f);
  EXPECT_NEAR(linear_to_srgb(1.0f), 1.0f, 1e-7);
  EXPECT_NEAR(srgb_to_linear(1.0f), 1.0f, 1e-7);
  // Middle grey: 18% reflectance encodes near 118/255; 0.5 encoded decodes to 0.21404.
  EXPECT_NEAR(linear_to_srgb(0.18f), 0.4613561, 1e-6);
  EXPECT_NEAR(srgb_to_linear(0.5f), 0.2140411, 1e-6);
  // The linear toe.
  EXPECT_NEAR(linear_to_srgb(0.001f), 0.01292f, 1e-9);
  EXPECT_NEAR(srgb_to_linear(0.02f), 0.02f / 12.92f, 1e-9);
  EXPECT_NEAR(linear_to_srgb(-0.001f), -0.01292f, 1e-9);
}

TEST(Color, SrgbPiecesMeetAtTheBoundary) {
  // IEC 61966-2-1's rounded constants leave a gap of about 3e-8 between the pieces.
  const float below = std::nextafter(0.0031308f, 0.0f);
  const float above = std::nextafter(0.0031308f, 1.0f);
  EXPECT_NEAR(linear_to_srgb(below), linear_to_srgb(above), 1e-7);
  const float below_encoded = std::nextafter(0.04045f, 0.0f);
  const float above_encoded = std::nextafter(0.04045f, 1.0f);
  EXPECT_NEAR(srgb_to_linear(below_encoded), srgb_to_linear(above_encoded), 1e-8);
}

TEST(Color, SrgbRoundTripsAcrossTheUnitInterval) {
  double worst = 0.0;
  for (int i = 0; i <= 100000; ++i) {
    const float x = static_cast<float>(i) / 100000.0f;
    worst = std::max(worst, std::abs(static_cast<double>(linear_to_srgb(srgb_to_linear(x))) - x));
    worst = std::max(worst, std::abs(static_cast<double>(srgb_to_linear(linear_to_srgb(x))) - x));
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(Color, SrgbIsMonotonic) {
  float previous = linear_to_srgb(0.0f);
  for (int i = 1; i <= 10000; ++i) {
    const float v = linear_to_srgb(static_cast<float>(i) / 10000.0f);
    ASSERT_GE(v, previous) << "at " << i;
    previous = v;
  }
}

TEST(Color, GammaRoundTripsAndKeepsSign) {
  EXPECT_NEAR(gamma_encode(0.25f, 2.0f), 0.5f, 1e-7);
  EXPECT_NEAR(gamma_decode(0.5f, 2.0f), 0.25f, 1e-7);
  EXPECT_NEAR(gamma_encode(-0.25f, 2.0f), -0.5f, 1e-7);
  EXPECT_NEAR(gamma_encode(8.0f, 3.0f), 2.0f, 1e-6);
  for (const float x : {-3.0f, -0.01f, 0.0f, 0.001f, 0.3f, 1.0f, 7.5f})
    EXPECT_NEAR(gamma_decode(gamma_encode(x, 2.2f), 2.2f), x, 1e-6 * std::max(1.0f, std::abs(x))) << x;
}

TEST(Color, ImageTransformsLeaveAlphaAlone) {
  Image image(3, 2, glm::vec4(0.18f, 0.5f, 1.0f, 0.25f));
  const Image encoded = linear_to_srgb(image);
  for (const glm::vec4& p : encoded.pixels()) {
    EXPECT_EQ(p.r, linear_to_srgb(0.18f));
    EXPECT_EQ(p.g, linear_to_srgb(0.5f));
    EXPECT_EQ(p.b, linear_to_srgb(1.0f));
    EXPECT_EQ(p.a, 0.25f);
  }
  const Image decoded = srgb_to_linear(encoded);
  EXPECT_NEAR(decoded.at(2, 1).r, 0.18f, 1e-6);
  EXPECT_EQ(decoded.at(2, 1).a, 0.25f);
  const Image gamma = gamma_encode(image, 2.0f);
  EXPECT_NEAR(gamma.at(0, 0).g, std::sqrt(0.5f), 1e-7);
  EXPECT_EQ(gamma.at(0, 0).a, 0.25f);
  EXPECT_NEAR(gamma_decode(gamma, 2.0f).at(1, 1).r, 0.18f, 1e-7);
}

}  // namespace rayfold
