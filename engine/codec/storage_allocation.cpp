#include "engine/codec/storage_allocation.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>

#include "engine/core/error.h"

namespace rayfold::codec {

std::vector<size_t> convex_hull(std::span<const RatePoint> curve) {
  std::vector<size_t> order(curve.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return curve[a].bytes != curve[b].bytes ? curve[a].bytes < curve[b].bytes : curve[a].mse < curve[b].mse;
  });
  // Only points that lower the error are worth their bytes; then the lower hull of those.
  std::vector<size_t> hull;
  for (size_t i : order) {
    if (!hull.empty() && curve[i].mse >= curve[hull.back()].mse) continue;
    while (hull.size() >= 2) {
      const RatePoint& a = curve[hull[hull.size() - 2]];
      const RatePoint& b = curve[hull.back()];
      const RatePoint& c = curve[i];
      // b lies on or above the chord a–c: it is never the best point for any slope.
      const double cross =
          (double(b.bytes) - double(a.bytes)) * (c.mse - a.mse) - (b.mse - a.mse) * (double(c.bytes) - double(a.bytes));
      if (cross > 0) break;
      hull.pop_back();
    }
    hull.push_back(i);
  }
  return hull;
}

namespace {

struct Item {
  const AllocationItem* source = nullptr;
  std::vector<size_t> hull;
  double weight = 0;
  size_t at = 0;  // chosen position on the hull
  bool fixed = false;
};

// The hull position minimizing weight·mse + λ·bytes: walk up while the next segment pays more
// than λ per byte.
size_t best_for(const Item& item, double lambda) {
  const auto& c = item.source->curve;
  size_t at = 0;
  while (at + 1 < item.hull.size()) {
    const RatePoint& a = c[item.hull[at]];
    const RatePoint& b = c[item.hull[at + 1]];
    const double gain = item.weight * (a.mse - b.mse);
    if (gain <= lambda * double(b.bytes - a.bytes)) break;
    ++at;
  }
  return at;
}

size_t bytes_of(const Item& item, size_t at) { return item.source->curve[item.hull[at]].bytes; }

// The smallest λ whose choices fit `budget` over the items `pick` selects (bisection on log λ);
// leaves those choices in the items. Returns λ, or 0 when even λ → 0 fits.
template <class Pick>
double solve_lambda(std::vector<Item>& items, size_t budget, Pick pick) {
  const auto total = [&](double lambda) {
    size_t bytes = 0;
    for (const Item& it : items)
      if (pick(it)) bytes += bytes_of(it, best_for(it, lambda));
    return bytes;
  };
  const auto apply = [&](double lambda) {
    for (Item& it : items)
      if (pick(it)) it.at = best_for(it, lambda);
  };
  double lo = 1e-30, hi = 1e30;
  if (total(lo) <= budget) {
    apply(0.0);
    return 0.0;
  }
  for (int i = 0; i < 200 && hi / lo > 1.0 + 1e-12; ++i) {
    const double mid = std::sqrt(lo * hi);
    (total(mid) <= budget ? hi : lo) = mid;
  }
  apply(hi);
  return hi;
}

// What the λ search leaves of the budget goes to the hull steps that buy the most weighted
// error per byte. Returns how many steps it bought.
size_t fill_budget(std::vector<Item>& items, size_t budget) {
  size_t bytes = 0;
  for (const Item& it : items) bytes += bytes_of(it, it.at);
  using Upgrade = std::pair<double, size_t>;  // gain per byte, item
  std::priority_queue<Upgrade> queue;
  const auto push = [&](size_t i) {
    const Item& it = items[i];
    if (it.at + 1 >= it.hull.size()) return;
    const auto& c = it.source->curve;
    const double gain = it.weight * (c[it.hull[it.at]].mse - c[it.hull[it.at + 1]].mse);
    queue.push({gain / double(bytes_of(it, it.at + 1) - bytes_of(it, it.at)), i});
  };
  for (size_t i = 0; i < items.size(); ++i) push(i);
  size_t steps = 0;
  while (!queue.empty()) {
    const size_t i = queue.top().second;
    queue.pop();
    const size_t extra = bytes_of(items[i], items[i].at + 1) - bytes_of(items[i], items[i].at);
    if (bytes + extra > budget) continue;
    bytes += extra;
    ++items[i].at;
    ++steps;
    push(i);
  }
  return steps;
}

std::vector<double> group_mse(const std::vector<Item>& items, size_t groups) {
  std::vector<double> mse(groups, 0.0);
  for (const Item& it : items)
    if (it.source->capped) mse[it.source->group] += it.source->share * it.source->curve[it.hull[it.at]].mse;
  return mse;
}

}  // namespace

Allocation allocate_storage(std::span<const AllocationItem> items_in, const AllocationSettings& settings) {
  size_t groups = settings.group_area.size();
  for (const AllocationItem& it : items_in) {
    if (it.curve.empty()) throw internal_error("an allocation item has no rate points");
    if (it.group >= groups) throw internal_error("allocation item of group {} with {} group areas", it.group, groups);
  }
  std::vector<Item> items(items_in.size());
  for (size_t i = 0; i < items.size(); ++i) {
    items[i].source = &items_in[i];
    items[i].hull = convex_hull(items_in[i].curve);
    items[i].weight = settings.group_area[items_in[i].group] * items_in[i].share;
  }
  size_t floor_bytes = 0;
  for (const Item& it : items) floor_bytes += bytes_of(it, 0);

  Allocation result;
  const auto all = [](const Item&) { return true; };
  result.lambda = solve_lambda(items, std::max(settings.budget_bytes, floor_bytes), all);
  result.upgrades_after_search = fill_budget(items, settings.budget_bytes);

  std::vector<bool> has_items(groups, false);
  for (const Item& it : items) has_items[it.source->group] = has_items[it.source->group] || it.source->capped;
  const size_t used_groups = size_t(std::count(has_items.begin(), has_items.end(), true));
  std::vector<double> mse = group_mse(items, groups);
  for (size_t g = 0; g < groups; ++g)
    if (has_items[g]) result.mean_group_mse += mse[g] / double(used_groups);

  // Second pass (thesis 4.5): against the first pass's mean M, every group above α·M gets the
  // slope that just brings it under, the others share what is left at a common slope; repeat
  // while that pushes another group above the same cap. The cap stays α·M: the mean of the
  // result is lower (the worst group improved most), and chasing it would pour the budget into
  // whichever object is hardest to code.
  if (settings.alpha > 0 && used_groups > 1) {
    const std::vector<Item> first_pass = items;
    const size_t first_pass_upgrades = result.upgrades_after_search;
    std::vector<bool> capped(groups, false);
    const double cap = settings.alpha * result.mean_group_mse;
    for (size_t round = 0; round < groups; ++round) {
      bool over = false;
      for (size_t g = 0; g < groups; ++g)
        if (has_items[g] && mse[g] > cap * (1.0 + 1e-6)) capped[g] = over = true;
      if (!over) break;
      for (Item& it : items) it.fixed = false;
      size_t capped_bytes = 0;
      for (size_t g = 0; g < groups; ++g) {
        if (!capped[g]) continue;
        // The largest λ at which the group alone stays under the cap.
        const auto group_mse_at = [&](double lambda) {
          double m = 0;
          for (const Item& it : items)
            if (it.source->group == g && it.source->capped)
              m += it.source->share * it.source->curve[it.hull[best_for(it, lambda)]].mse;
          return m;
        };
        double lo = 1e-30, hi = 1e30;
        for (int i = 0; i < 200 && hi / lo > 1.0 + 1e-12; ++i) {
          const double mid = std::sqrt(lo * hi);
          (group_mse_at(mid) <= cap ? lo : hi) = mid;
        }
        for (Item& it : items)
          if (it.source->group == g && it.source->capped) {
            it.at = best_for(it, lo);
            it.fixed = true;
            capped_bytes += bytes_of(it, it.at);
          }
      }
      size_t rest_floor = 0;
      for (const Item& it : items)
        if (!it.fixed) rest_floor += bytes_of(it, 0);
      if (capped_bytes + rest_floor > settings.budget_bytes) {
        result.cap_met = false;
        items = first_pass;
        result.upgrades_after_search = first_pass_upgrades;
        std::fill(capped.begin(), capped.end(), false);
        break;
      }
      solve_lambda(items, settings.budget_bytes - capped_bytes, [](const Item& it) { return !it.fixed; });
      result.upgrades_after_search = fill_budget(items, settings.budget_bytes);
      mse = group_mse(items, groups);
    }
    for (size_t g = 0; g < groups; ++g)
      if (capped[g]) result.capped_groups.push_back(static_cast<uint32_t>(g));
  }

  size_t bytes = 0;
  for (const Item& it : items) bytes += bytes_of(it, it.at);
  result.bytes = bytes;
  result.group_mse = group_mse(items, groups);
  result.choice.resize(items.size());
  for (size_t i = 0; i < items.size(); ++i) result.choice[i] = items[i].hull[items[i].at];
  return result;
}

}  // namespace rayfold::codec
