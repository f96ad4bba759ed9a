// The cube atlas environment maps are coded as (engine/codec/cube_atlas.h): its layout, an exact
// round trip of signed chains with and without coverage, and residuals that vanish where a
// level is the decimation of the level above it.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/codec/cube_atlas.h"
#include "engine/core/error.h"

namespace rayfold::codec {
namespace {

std::vector<Image> random_chain(uint32_t size, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> value(-0.5f, 40.0f), alpha(0.0f, 1.0f);
  std::vector<Image> levels;
  for (uint32_t n = size; n >= 1; n /= 2) {
    Image level(int(n), int(6 * n));
    for (glm::vec4& p : level.pixels()) p = glm::vec4(value(rng), value(rng), value(rng), alpha(rng));
    levels.push_back(std::move(level));
  }
  return levels;
}

TEST(CubeAtlas, TheCodedDomainIsTexturesGammaUpToOneThenLogarithmic) {
  EXPECT_NEAR(map_encode(0.25f, 2.2f), std::pow(0.25, 1 / 2.2), 1e-6);
  EXPECT_NEAR(map_encode(-0.25f, 2.2f), -std::pow(0.25, 1 / 2.2), 1e-6);
  EXPECT_NEAR(map_encode(250.0f, 2.2f), 1.0 + std::log(250.0) / 2.2, 1e-5);
  // Continuous with its slope at 1.
  const float h = 1e-3f;
  EXPECT_NEAR((map_encode(1.0f + h, 2.2f) - map_encode(1.0f, 2.2f)) / h,
              (map_encode(1.0f, 2.2f) - map_encode(1.0f - h, 2.2f)) / h, 1e-3);
  for (float x : {-300.0f, -1.5f, -0.01f, 0.0f, 0.3f, 1.0f, 7.0f, 1e4f})
    EXPECT_NEAR(map_decode(map_encode(x, 2.2f), 2.2f), x, 1e-5 * (1 + std::abs(x))) << x;
}

TEST(CubeAtlas, LaysTheLevelsSideBySide) {
  EXPECT_EQ(cube_level_count(16), 5u);
  EXPECT_EQ(cube_level_count(1), 1u);
  EXPECT_EQ(cube_atlas_width(16, false), 32u);
  EXPECT_EQ(cube_atlas_width(16, true), 64u);
  EXPECT_EQ(cube_atlas_height(16), 96u);
  EXPECT_EQ(cube_atlas_level_x(16, 0), 0u);
  EXPECT_EQ(cube_atlas_level_x(16, 1), 16u);
  EXPECT_EQ(cube_atlas_level_x(16, 4), 30u);
}

TEST(CubeAtlas, RoundTripsSignedChainsWithAndWithoutCoverage) {
  for (bool coverage : {false, true}) {
    const std::vector<Image> chain = random_chain(16, coverage ? 3 : 4);
    const LevelImage atlas = cube_atlas(chain, coverage, 2.2f);
    const std::vector<Image> back = cube_levels(atlas, 16, coverage, 2.2f);
    ASSERT_EQ(back.size(), chain.size());
    double worst = 0;
    for (size_t l = 0; l < chain.size(); ++l)
      for (size_t p = 0; p < chain[l].pixel_count(); ++p)
        for (int c = 0; c < 4; ++c) {
          const float expected = c < 3 || coverage ? chain[l].pixels()[p][c] : 1.0f;
          worst = std::max(worst, std::abs(double(back[l].pixels()[p][c]) - expected) / (1.0 + std::abs(expected)));
        }
    // Relative float rounding, accumulated over at most five levels of residuals.
    EXPECT_LT(worst, 1e-5) << "coverage " << coverage;
  }
}

TEST(CubeAtlas, ALevelThatIsTheDecimationOfTheOneAboveCostsOnlyZeros) {
  // Level 0 random, every coarser level the 2 × 2 average of the one above in the coded domain.
  const float gamma = 2.2f;
  std::vector<Image> chain = random_chain(8, 5);
  for (size_t l = 1; l < chain.size(); ++l)
    for (int y = 0; y < chain[l].height(); ++y)
      for (int x = 0; x < chain[l].width(); ++x)
        for (int c = 0; c < 3; ++c) {
          const Image& f = chain[l - 1];
          const float g =
              0.25f * (map_encode(f.at(2 * x, 2 * y)[c], gamma) + map_encode(f.at(2 * x + 1, 2 * y)[c], gamma) +
                       map_encode(f.at(2 * x, 2 * y + 1)[c], gamma) + map_encode(f.at(2 * x + 1, 2 * y + 1)[c], gamma));
          chain[l].at(x, y)[c] = map_decode(g, gamma);
        }
  const LevelImage atlas = cube_atlas(chain, false, gamma);
  double level0 = 0, rest = 0;
  for (uint32_t y = 0; y < atlas.height; ++y)
    for (uint32_t x = 0; x < atlas.width; ++x)
      for (int c = 0; c < 3; ++c) (x < 8 ? level0 : rest) += std::abs(atlas.at(x, y, c));
  EXPECT_GT(level0, 100.0);
  EXPECT_LT(rest, 1e-3) << "the coarser levels' residuals are zero up to rounding";
}

TEST(CubeAtlas, RefusesAChainThatIsNotACubes) {
  std::vector<Image> chain = random_chain(8, 6);
  chain.pop_back();
  EXPECT_THROW(cube_atlas(chain, false, 2.2f), Error);
  EXPECT_THROW(cube_levels(LevelImage(16, 40), 8, false, 2.2f), Error);
  EXPECT_THROW(cube_levels(LevelImage(24, 36), 6, false, 2.2f), Error);
}

}  // namespace
}  // namespace rayfold::codec
