// The Laplacian pyramid over parameter blocks: schedules, exact reconstruction without
// quantization, the top level as the block's average, and the adaptive choice of which
// dimension to halve first.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "engine/codec/laplacian_pyramid.h"

namespace rayfold::codec {
namespace {

std::vector<LevelImage> random_leaves(size_t n, uint32_t w, uint32_t h, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> value(0.0f, 1.5f);
  std::vector<LevelImage> leaves;
  for (size_t i = 0; i < n; ++i) {
    LevelImage image(w, h);
    for (float& v : image.rgb) v = value(rng);
    leaves.push_back(std::move(image));
  }
  return leaves;
}

size_t product(const std::vector<uint32_t>& v) {
  size_t n = 1;
  for (uint32_t x : v) n *= x;
  return n;
}

std::vector<uint32_t> unflatten(size_t i, const std::vector<uint32_t>& count) {
  std::vector<uint32_t> out(count.size());
  for (size_t d = 0; d < count.size(); ++d) {
    out[d] = static_cast<uint32_t>(i % count[d]);
    i /= count[d];
  }
  return out;
}

double max_abs_difference(const LevelImage& a, const LevelImage& b) {
  double worst = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) worst = std::max(worst, std::abs(double(a.rgb[i]) - double(b.rgb[i])));
  return worst;
}

TEST(LaplacianPyramid, UniformScheduleHalvesEveryDimensionPerLevel) {
  const std::vector<uint32_t> count{8, 8};
  const std::vector<Shift> s = uniform_schedule(count);
  ASSERT_EQ(s.size(), 4u);
  EXPECT_EQ(s[0], (Shift{3, 3}));
  EXPECT_EQ(s[1], (Shift{2, 2}));
  EXPECT_EQ(s[3], (Shift{0, 0}));
  EXPECT_TRUE(is_valid_schedule(count, s));
  // An uneven block: 8 × 3 halves the short side twice (3 → 2 → 1), then only the long one.
  const std::vector<Shift> uneven = uniform_schedule(std::vector<uint32_t>{8, 3});
  ASSERT_EQ(uneven.size(), 4u);
  EXPECT_EQ(uneven[0], (Shift{3, 2}));
  EXPECT_EQ(uneven[1], (Shift{2, 1}));
  EXPECT_EQ(uneven[2], (Shift{1, 0}));
  EXPECT_EQ(level_grid(std::vector<uint32_t>{8, 3}, uneven[1]), (std::vector<uint32_t>{2, 2}));
  EXPECT_FALSE(is_valid_schedule(count, std::vector<Shift>{{3, 3}, {3, 3}, {0, 0}}));  // a level that adds nothing
  EXPECT_FALSE(is_valid_schedule(count, std::vector<Shift>{{3, 3}, {1, 2}, {2, 0}, {0, 0}}));  // a shift grows back
  EXPECT_FALSE(is_valid_schedule(count, std::vector<Shift>{{2, 3}, {0, 0}}));  // does not reach one cell
}

// Without quantization every leaf comes back to float rounding: the levels telescope.
TEST(LaplacianPyramid, ReconstructsEveryLeafExactly) {
  const std::vector<std::vector<uint32_t>> counts{{8, 8}, {8, 4}, {3, 5}, {4, 2, 3}, {1, 6}};
  for (const std::vector<uint32_t>& count : counts) {
    const std::vector<LevelImage> leaves = random_leaves(product(count), 5, 3, 7);
    const LaplacianPyramid p = LaplacianPyramid::build(leaves, count, uniform_schedule(count));
    EXPECT_EQ(p.level(0).size(), 1u);
    EXPECT_EQ(p.level(p.level_count() - 1).size(), leaves.size());
    for (size_t i = 0; i < leaves.size(); ++i) {
      const std::vector<uint32_t> leaf = unflatten(i, count);
      // Values up to 1.5 summed over at most 6 levels: a few float epsilons.
      EXPECT_LT(max_abs_difference(p.reconstruct(leaf), leaves[i]), 1e-5)
          << "leaf " << i << " of " << count.size() << "-d block";
    }
  }
}

TEST(LaplacianPyramid, AnyValidScheduleReconstructsExactly) {
  const std::vector<uint32_t> count{8, 8};
  const std::vector<Shift> schedule{{3, 3}, {3, 1}, {3, 0}, {1, 0}, {0, 0}};
  ASSERT_TRUE(is_valid_schedule(count, schedule));
  const std::vector<LevelImage> leaves = random_leaves(64, 4, 4, 11);
  const LaplacianPyramid p = LaplacianPyramid::build(leaves, count, schedule);
  EXPECT_EQ(p.level(1).size(), 4u);   // 1 × 4 cells
  EXPECT_EQ(p.level(3).size(), 32u);  // 4 × 8
  EXPECT_EQ(p.leaves_of(1, 0), 16u);
  for (size_t i = 0; i < leaves.size(); ++i)
    EXPECT_LT(max_abs_difference(p.reconstruct(unflatten(i, count)), leaves[i]), 1e-5);
}

// The [1 3 3 1]/8 filter with replicated edges gives every child the same total weight, so
// the top level is the plain average of the block (powers of two).
TEST(LaplacianPyramid, TopLevelIsTheBlockAverage) {
  const std::vector<uint32_t> count{8, 4};
  const std::vector<LevelImage> leaves = random_leaves(32, 2, 2, 3);
  const LaplacianPyramid p = LaplacianPyramid::build(leaves, count, uniform_schedule(count));
  for (size_t v = 0; v < leaves[0].rgb.size(); ++v) {
    double mean = 0;
    for (const LevelImage& leaf : leaves) mean += leaf.rgb[v] / double(leaves.size());
    EXPECT_NEAR(p.level(0)[0].rgb[v], mean, 1e-5);
  }
}

// Leaves that vary along dimension 0 but not along dimension 1: halving dimension 1 leaves no
// detail, so the greedy search removes dimension 1's halvings first (nearest the leaves).
TEST(LaplacianPyramid, AdaptiveScheduleHalvesTheCoherentDimensionFirst) {
  const std::vector<uint32_t> count{8, 8};
  std::vector<LevelImage> leaves;
  for (uint32_t j = 0; j < 8; ++j)
    for (uint32_t i = 0; i < 8; ++i) {
      LevelImage image(8, 8);
      for (size_t v = 0; v < image.rgb.size(); ++v)
        image.rgb[v] = 0.5f + 0.4f * std::sin(1.7f * float(i) + 0.3f * float(v));
      leaves.push_back(std::move(image));
    }
  // Bytes proxy: one per value that a quantizer of step 1/64 would not zero.
  const auto bytes = [](const LevelImage& image) {
    size_t n = 0;
    for (float v : image.rgb) n += std::abs(v) > 1.0f / 128 ? 1 : 0;
    return n;
  };
  const std::vector<Shift> schedule = adaptive_schedule(leaves, count, bytes);
  ASSERT_TRUE(is_valid_schedule(count, schedule));
  // The level above the leaves has halved dimension 1 only, twice (8×8 → 8×2 samples).
  EXPECT_EQ(schedule[schedule.size() - 2], (Shift{0, 2}));
  // And the adaptive pyramid codes smaller than the uniform one by that proxy.
  const auto total = [&](const std::vector<Shift>& s) {
    const LaplacianPyramid p = LaplacianPyramid::build(leaves, count, s);
    size_t n = 0;
    for (size_t k = 0; k < p.level_count(); ++k)
      for (const LevelImage& image : p.level(k)) n += bytes(image);
    return n;
  };
  EXPECT_LT(total(schedule), total(uniform_schedule(count)));
  const LaplacianPyramid adaptive = LaplacianPyramid::build(leaves, count, schedule);
  for (size_t i = 0; i < leaves.size(); ++i)
    EXPECT_LT(max_abs_difference(adaptive.reconstruct(unflatten(i, count)), leaves[i]), 1e-5);
}

}  // namespace
}  // namespace rayfold::codec
