// Storage allocation: equal slopes under the budget, the budget met closely, the α cap.
// The curves are synthetic operational RD curves of the usual shape, mse = σ²·2^(−2·bits/texel),
// sampled at a ladder of rates like a codec's, so the expected figures are known in closed form.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "engine/codec/storage_allocation.h"

namespace rayfold::codec {
namespace {

AllocationItem synthetic_item(double variance, size_t texels, uint32_t group, double share) {
  AllocationItem item;
  item.group = group;
  item.share = share;
  item.curve.push_back({-1, 0, variance});  // dropped: the image's own energy
  for (int q = 0; q < 16; ++q) {
    const double bits_per_texel = 0.125 * std::pow(1.35, q);
    item.curve.push_back({double(q), size_t(std::ceil(bits_per_texel * double(texels) / 8.0)) + 4,
                          variance * std::pow(2.0, -2.0 * bits_per_texel)});
  }
  return item;
}

std::vector<AllocationItem> random_items(size_t n, uint32_t groups, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> log_variance(-8.0, -1.0);
  std::vector<AllocationItem> items;
  for (size_t i = 0; i < n; ++i)
    items.push_back(synthetic_item(std::exp(log_variance(rng)), 4096, uint32_t(i % groups), 1.0 / double(n / groups)));
  return items;
}

// Slope of the hull segment from point a to point b: weighted error saved per byte.
double slope(const AllocationItem& item, double weight, size_t a, size_t b) {
  return weight * (item.curve[a].mse - item.curve[b].mse) / (double(item.curve[b].bytes) - double(item.curve[a].bytes));
}

TEST(StorageAllocation, ConvexHullDropsDominatedAndConcavePoints) {
  const std::vector<RatePoint> curve{{0, 0, 1.0},  {1, 10, 0.5}, {2, 20, 0.45},
                                     {3, 30, 0.1}, {4, 25, 0.6}, {5, 40, 0.09}};
  // (20, 0.45) lies above the chord (10, 0.5)–(30, 0.1); (25, 0.6) is worse than fewer bytes.
  EXPECT_EQ(convex_hull(curve), (std::vector<size_t>{0, 1, 3, 5}));
}

TEST(StorageAllocation, EqualSlopesAndTheBudgetMet) {
  const std::vector<AllocationItem> items = random_items(600, 6, 1);
  AllocationSettings settings;
  settings.group_area = {1000, 2000, 500, 800, 4000, 100};
  settings.alpha = 0;  // the first pass alone
  size_t all_bytes = 0;
  for (const AllocationItem& it : items) all_bytes += it.curve.back().bytes;
  settings.budget_bytes = all_bytes / 10;
  const Allocation a = allocate_storage(items, settings);
  EXPECT_LE(a.bytes, settings.budget_bytes);
  EXPECT_GE(double(a.bytes), 0.97 * double(settings.budget_bytes));
  ASSERT_GT(a.lambda, 0.0);
  // Each chosen point lies where the hull's slopes bracket the common λ: the next segment pays
  // less than λ per byte, the previous one more (within 1e-6 relative), except the few hull
  // steps the budget's remainder bought after the search.
  size_t off_slope = 0;
  for (size_t i = 0; i < items.size(); ++i) {
    const std::vector<size_t> hull = convex_hull(items[i].curve);
    const size_t at = size_t(std::find(hull.begin(), hull.end(), a.choice[i]) - hull.begin());
    ASSERT_LT(at, hull.size()) << "item " << i << " chose a point off its hull";
    const double w = settings.group_area[items[i].group] * items[i].share;
    const bool below = at + 1 == hull.size() || slope(items[i], w, hull[at], hull[at + 1]) <= a.lambda * (1 + 1e-6);
    const bool above = at == 0 || slope(items[i], w, hull[at - 1], hull[at]) >= a.lambda * (1 - 1e-6);
    if (!(below && above)) ++off_slope;
  }
  EXPECT_LE(off_slope, a.upgrades_after_search);
  EXPECT_LT(a.upgrades_after_search, items.size() / 20);
}

// Screen area weights the error: the same textures on a larger object get more bytes.
TEST(StorageAllocation, LargerObjectsGetLowerError) {
  std::vector<AllocationItem> items;
  for (uint32_t g = 0; g < 2; ++g)
    for (int i = 0; i < 50; ++i) items.push_back(synthetic_item(0.01, 4096, g, 1.0 / 50));
  AllocationSettings settings;
  settings.group_area = {100, 10000};
  settings.alpha = 0;
  settings.budget_bytes = 50 * 2 * 300;
  const Allocation a = allocate_storage(items, settings);
  EXPECT_LT(a.group_mse[1], 0.5 * a.group_mse[0]);
}

TEST(StorageAllocation, AlphaCapHoldsAfterTheSecondPass) {
  // Group 0 is tiny on screen, so the first pass starves it far above the mean.
  std::vector<AllocationItem> items;
  for (uint32_t g = 0; g < 4; ++g)
    for (int i = 0; i < 40; ++i) items.push_back(synthetic_item(0.02, 4096, g, 1.0 / 40));
  AllocationSettings settings;
  settings.group_area = {10, 5000, 5000, 5000};
  settings.budget_bytes = 4 * 40 * 400;
  settings.alpha = 0;
  const Allocation uncapped = allocate_storage(items, settings);
  ASSERT_GT(uncapped.group_mse[0], 1.25 * uncapped.mean_group_mse) << "the test needs a group above the cap";

  settings.alpha = 1.25;
  const Allocation a = allocate_storage(items, settings);
  EXPECT_TRUE(a.cap_met);
  EXPECT_EQ(a.capped_groups, (std::vector<uint32_t>{0}));
  EXPECT_LE(a.bytes, settings.budget_bytes);
  // The cap is α × the first pass's mean (thesis 4.5), which the result reports.
  EXPECT_DOUBLE_EQ(a.mean_group_mse, uncapped.mean_group_mse);
  for (size_t g = 0; g < 4; ++g) EXPECT_LE(a.group_mse[g], 1.25 * a.mean_group_mse * (1 + 1e-6)) << "group " << g;
  // The bytes came from the other groups, whose error rose.
  EXPECT_GT(a.group_mse[1], uncapped.group_mse[1]);
}

TEST(StorageAllocation, ABudgetBelowTheFloorTakesTheCheapestPoints) {
  const std::vector<AllocationItem> items = random_items(10, 2, 3);
  AllocationSettings settings;
  settings.group_area = {1, 1};
  settings.budget_bytes = 0;
  const Allocation a = allocate_storage(items, settings);
  EXPECT_EQ(a.bytes, 0u);  // every item has a 0-byte point
  for (size_t i = 0; i < items.size(); ++i) EXPECT_EQ(items[i].curve[a.choice[i]].bytes, 0u);
}

}  // namespace
}  // namespace rayfold::codec
