#pragma once
// Storage allocation across level images, lighting layers and objects (docs/design.md, "Texture compression";
// thesis 4.5). Every level image has a rate–distortion curve; the allocation picks one point
// per image so that the weighted sum of MSE is least under a byte budget — the points of equal
// slope on every curve, found by a 1D search on the slope λ. The weight of an image is its
// object's screen area times the share of the object's leaves it is added to, which makes the
// sum the expected squared error on the screen. A second pass then gives more bytes to any
// object whose MSE exceeds α times the first pass's mean over objects, taken from the others.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/codec/level_codec.h"  // RatePoint

namespace rayfold::codec {

struct AllocationItem {
  std::vector<RatePoint> curve;  // any order; typically includes a 0-byte point (image dropped)
  uint32_t group = 0;            // the object, for the α cap
  double share = 1.0;            // the group's MSE gets share · mse (leaves of the image / the object's leaves)
  // Whether the item's error counts toward its group's MSE, which the α cap bounds. An
  // environment map's does not: its error reaches the screen scaled by the Fresnel factor and
  // clipped where the reflection saturates, so it is not comparable with a texture's.
  bool capped = true;
};

struct AllocationSettings {
  size_t budget_bytes = 0;
  std::vector<double> group_area;  // screen area per group (pixels); weight = area · share
  double alpha = 1.25;             // no group's MSE above alpha × the mean; ≤ 0 turns the cap off
};

struct Allocation {
  std::vector<size_t> choice;  // per item: index into its curve
  size_t bytes = 0;
  double lambda = 0;                    // the common slope of the first pass (weighted MSE per byte)
  std::vector<double> group_mse;        // per group: Σ share · mse of the chosen points
  double mean_group_mse = 0;            // mean of group_mse over groups with items, after the first pass
  std::vector<uint32_t> capped_groups;  // groups the second pass gave their own slope
  bool cap_met = true;                  // false when the budget cannot bring every group under the cap
  size_t upgrades_after_search = 0;     // hull steps bought with what the λ search left of the budget
};

Allocation allocate_storage(std::span<const AllocationItem> items, const AllocationSettings& settings);

// The lower convex hull of a curve (by bytes, then weighted error), as indices into it from
// the fewest bytes: the only points an equal-slope allocation can choose.
std::vector<size_t> convex_hull(std::span<const RatePoint> curve);

}  // namespace rayfold::codec
