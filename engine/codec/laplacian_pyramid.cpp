#include "engine/codec/laplacian_pyramid.h"

#include <algorithm>
#include <limits>
#include <numeric>

#include "engine/core/error.h"

namespace rayfold::codec {
namespace {

size_t product(std::span<const uint32_t> v) {
  size_t n = 1;
  for (uint32_t x : v) n *= x;
  return n;
}

// Row-major (dimension 0 fastest) index ↔ per-dimension index over `grid`.
std::vector<uint32_t> unflatten(size_t index, std::span<const uint32_t> grid) {
  std::vector<uint32_t> out(grid.size());
  for (size_t d = 0; d < grid.size(); ++d) {
    out[d] = static_cast<uint32_t>(index % grid[d]);
    index /= grid[d];
  }
  return out;
}
uint32_t flatten(std::span<const uint32_t> index, std::span<const uint32_t> grid) {
  size_t out = 0;
  for (size_t d = grid.size(); d-- > 0;) out = out * grid[d] + index[d];
  return static_cast<uint32_t>(out);
}

void accumulate(LevelImage& into, const LevelImage& image, float weight) {
  for (size_t i = 0; i < into.rgb.size(); ++i) into.rgb[i] += weight * image.rgb[i];
}

// Halves a grid of images once along dimension d: cell i of the result is the [1 3 3 1]/8
// Gaussian of children 2i-1 … 2i+2, the edges replicated, so an odd last cell is still a
// weighted average of what is there.
std::vector<LevelImage> halve(const std::vector<LevelImage>& images, std::vector<uint32_t>& grid, size_t d) {
  const uint32_t n = grid[d];
  std::vector<uint32_t> out_grid = grid;
  out_grid[d] = (n + 1) / 2;
  std::vector<LevelImage> out(product(out_grid));
  const float weights[4] = {1.0f / 8, 3.0f / 8, 3.0f / 8, 1.0f / 8};
  for (size_t c = 0; c < out.size(); ++c) {
    std::vector<uint32_t> index = unflatten(c, out_grid);
    const int i = static_cast<int>(index[d]);
    LevelImage sum(images.front().width, images.front().height);
    for (int t = 0; t < 4; ++t) {
      const int child = std::clamp(2 * i - 1 + t, 0, static_cast<int>(n) - 1);
      std::vector<uint32_t> source = index;
      source[d] = static_cast<uint32_t>(child);
      accumulate(sum, images[flatten(source, grid)], weights[t]);
    }
    out[c] = std::move(sum);
  }
  grid = std::move(out_grid);
  return out;
}

Shift step_of(const Shift& coarse, const Shift& fine) {
  Shift take(coarse.size());
  for (size_t d = 0; d < coarse.size(); ++d) take[d] = static_cast<uint8_t>(coarse[d] - fine[d]);
  return take;
}

// The Gaussian level `take` halvings above `images` (grid updated to the parent's).
std::vector<LevelImage> reduce(std::vector<LevelImage> images, std::vector<uint32_t>& grid,
                               std::span<const uint8_t> take) {
  for (size_t d = 0; d < grid.size(); ++d)
    for (int h = 0; h < take[d]; ++h) images = halve(images, grid, d);
  return images;
}

// images -= parent replicated to the images' grid: the detail level.
void subtract_parent(std::vector<LevelImage>& images, std::span<const uint32_t> grid,
                     const std::vector<LevelImage>& parent, std::span<const uint32_t> parent_grid,
                     std::span<const uint8_t> take) {
  for (size_t c = 0; c < images.size(); ++c) {
    std::vector<uint32_t> cell = unflatten(c, grid);
    for (size_t d = 0; d < grid.size(); ++d) cell[d] >>= take[d];
    accumulate(images[c], parent[flatten(cell, parent_grid)], -1.0f);
  }
}

}  // namespace

uint8_t halvings_to_one(uint32_t count) {
  uint8_t h = 0;
  while ((uint64_t{1} << h) < count) ++h;
  return h;
}

std::vector<uint32_t> level_grid(std::span<const uint32_t> count, std::span<const uint8_t> shift) {
  std::vector<uint32_t> grid(count.size());
  for (size_t d = 0; d < count.size(); ++d)
    grid[d] = static_cast<uint32_t>((uint64_t{count[d]} + (uint64_t{1} << shift[d]) - 1) >> shift[d]);
  return grid;
}

uint32_t level_cell(std::span<const uint32_t> count, std::span<const uint8_t> shift, std::span<const uint32_t> leaf) {
  const std::vector<uint32_t> grid = level_grid(count, shift);
  std::vector<uint32_t> cell(count.size());
  for (size_t d = 0; d < count.size(); ++d) cell[d] = leaf[d] >> shift[d];
  return flatten(cell, grid);
}

std::vector<Shift> uniform_schedule(std::span<const uint32_t> count) {
  Shift top(count.size());
  for (size_t d = 0; d < count.size(); ++d) top[d] = halvings_to_one(count[d]);
  std::vector<Shift> schedule{top};
  while (std::any_of(schedule.back().begin(), schedule.back().end(), [](uint8_t s) { return s > 0; })) {
    Shift next = schedule.back();
    for (uint8_t& s : next)
      if (s > 0) --s;
    schedule.push_back(next);
  }
  return schedule;
}

bool is_valid_schedule(std::span<const uint32_t> count, std::span<const Shift> schedule) {
  if (schedule.empty()) return false;
  for (const Shift& s : schedule)
    if (s.size() != count.size()) return false;
  for (size_t d = 0; d < count.size(); ++d) {
    if (count[d] == 0 || schedule.front()[d] != halvings_to_one(count[d]) || schedule.back()[d] != 0) return false;
    for (size_t k = 1; k < schedule.size(); ++k)
      if (schedule[k][d] > schedule[k - 1][d]) return false;
  }
  for (size_t k = 1; k < schedule.size(); ++k)
    if (schedule[k] == schedule[k - 1]) return false;  // a level that adds nothing
  return true;
}

LaplacianPyramid LaplacianPyramid::build(std::span<const LevelImage> leaves, std::span<const uint32_t> count,
                                         std::span<const Shift> schedule) {
  if (!is_valid_schedule(count, schedule)) throw internal_error("invalid pyramid schedule");
  if (leaves.size() != product(count))
    throw internal_error("a pyramid over {} samples was given {} leaves", product(count), leaves.size());
  for (const LevelImage& leaf : leaves)
    if (leaf.width != leaves.front().width || leaf.height != leaves.front().height)
      throw internal_error("the leaves of a pyramid differ in size");

  LaplacianPyramid p;
  p.count_.assign(count.begin(), count.end());
  p.schedule_.assign(schedule.begin(), schedule.end());
  const size_t levels = schedule.size();

  // The Gaussian levels, from the leaves up.
  std::vector<std::vector<LevelImage>> gaussian(levels);
  gaussian[levels - 1].assign(leaves.begin(), leaves.end());
  for (size_t k = levels - 1; k-- > 0;) {
    std::vector<uint32_t> grid = level_grid(count, schedule[k + 1]);
    gaussian[k] = reduce(gaussian[k + 1], grid, step_of(schedule[k], schedule[k + 1]));
  }
  // The details: each Gaussian level minus its parent replicated to its grid.
  // Finest first, so that each level's parent is still there to subtract.
  p.levels_.resize(levels);
  for (size_t k = levels; k-- > 1;) {
    p.levels_[k] = std::move(gaussian[k]);
    subtract_parent(p.levels_[k], level_grid(count, schedule[k]), gaussian[k - 1], level_grid(count, schedule[k - 1]),
                    step_of(schedule[k - 1], schedule[k]));
  }
  p.levels_[0] = std::move(gaussian[0]);
  return p;
}

uint32_t LaplacianPyramid::leaves_of(size_t k, uint32_t cell) const {
  const std::vector<uint32_t> index = unflatten(cell, level_grid(count_, schedule_[k]));
  uint32_t n = 1;
  for (size_t d = 0; d < count_.size(); ++d) {
    const uint64_t first = uint64_t{index[d]} << schedule_[k][d];
    const uint64_t end = std::min<uint64_t>(count_[d], (uint64_t{index[d]} + 1) << schedule_[k][d]);
    n *= static_cast<uint32_t>(end - first);
  }
  return n;
}

LevelImage LaplacianPyramid::reconstruct(std::span<const uint32_t> leaf) const {
  return reconstruct_leaf(count_, schedule_, leaf,
                          [&](size_t level, uint32_t cell) -> const LevelImage& { return levels_[level][cell]; });
}

LevelImage reconstruct_leaf(std::span<const uint32_t> count, std::span<const Shift> schedule,
                            std::span<const uint32_t> leaf,
                            const std::function<const LevelImage&(size_t level, uint32_t cell)>& image_of) {
  LevelImage sum;
  for (size_t k = 0; k < schedule.size(); ++k) {
    const LevelImage& image = image_of(k, level_cell(count, schedule[k], leaf));
    if (k == 0) sum = image;
    else accumulate(sum, image, 1.0f);
  }
  return sum;
}

namespace {

// Every way of removing `m` halvings from `remaining`, at most remaining[d] along d.
void removals(const Shift& remaining, int m, size_t d, Shift& current, std::vector<Shift>& out) {
  if (d == remaining.size()) {
    if (m == 0) out.push_back(current);
    return;
  }
  for (int take = 0; take <= std::min<int>(m, remaining[d]); ++take) {
    current[d] = static_cast<uint8_t>(take);
    removals(remaining, m - take, d + 1, current, out);
  }
  current[d] = 0;
}

size_t pyramid_bytes(const LaplacianPyramid& p, size_t first_level,
                     const std::function<size_t(const LevelImage&)>& coded_bytes) {
  size_t bytes = 0;
  for (size_t k = first_level; k < p.level_count(); ++k)
    for (const LevelImage& image : p.level(k)) bytes += coded_bytes(image);
  return bytes;
}

}  // namespace

std::vector<Shift> adaptive_schedule(std::span<const LevelImage> leaves, std::span<const uint32_t> count,
                                     const std::function<size_t(const LevelImage&)>& coded_bytes) {
  const size_t dims = count.size();
  Shift top(dims), shift(dims, 0);
  for (size_t d = 0; d < dims; ++d) top[d] = halvings_to_one(count[d]);
  std::vector<Shift> bottom_up{shift};
  std::vector<LevelImage> gaussian(leaves.begin(), leaves.end());  // the current level's Gaussian images
  for (;;) {
    Shift remaining(dims);
    int most = 0;
    for (size_t d = 0; d < dims; ++d) {
      remaining[d] = static_cast<uint8_t>(top[d] - shift[d]);
      most = std::max<int>(most, remaining[d]);
    }
    if (most == 0) break;
    // As many halvings as the uniform pyramid's next level would take from the leaves' side.
    const int m = static_cast<int>(std::count(remaining.begin(), remaining.end(), static_cast<uint8_t>(most)));
    std::vector<Shift> candidates;
    Shift scratch(dims, 0);
    removals(remaining, m, 0, scratch, candidates);

    const std::vector<uint32_t> grid = level_grid(count, shift);
    size_t best_bytes = std::numeric_limits<size_t>::max();
    Shift best;
    std::vector<LevelImage> best_parent;
    for (const Shift& take : candidates) {
      // The detail level this step leaves, and the uniform pyramid over its parent.
      std::vector<uint32_t> parent_grid = grid;
      std::vector<LevelImage> parent = reduce(gaussian, parent_grid, take);
      std::vector<LevelImage> detail = gaussian;
      subtract_parent(detail, grid, parent, parent_grid, take);
      const LaplacianPyramid rest = LaplacianPyramid::build(parent, parent_grid, uniform_schedule(parent_grid));
      size_t bytes = pyramid_bytes(rest, 0, coded_bytes);
      for (const LevelImage& image : detail) bytes += coded_bytes(image);
      if (bytes < best_bytes) {  // ties keep the first candidate: deterministic
        best_bytes = bytes;
        best = take;
        best_parent = std::move(parent);
      }
    }
    for (size_t d = 0; d < dims; ++d) shift[d] = static_cast<uint8_t>(shift[d] + best[d]);
    bottom_up.push_back(shift);
    gaussian = std::move(best_parent);
  }
  return {bottom_up.rbegin(), bottom_up.rend()};
}

}  // namespace rayfold::codec
