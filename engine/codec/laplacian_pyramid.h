#pragma once
// The Laplacian pyramid over a parameter block (docs/design.md, "Texture compression"; thesis 4.3). The leaves are
// the block's textures, one per parameter sample; each coarser level Gaussian-filters and halves
// the one below along some dimensions, up to a single image that averages the block. Every level
// stores the detail to add to the level above it, replicated to its grid, so a leaf is the sum of
// one image per level — the nearest-sample reconstruction a player does with image additions.
//
// A *schedule* says which dimensions each level halves: levels[k][d] is how many times the
// leaves were halved along d to reach level k (top first, the last level all zero). Adaptive
// pyramids halve the less coherent dimensions later (adaptive_schedule).

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "engine/codec/level_image.h"

namespace rayfold::codec {

using Shift = std::vector<uint8_t>;  // halvings per dimension

// Cells of a level along each dimension: ⌈count[d] / 2^shift[d]⌉.
std::vector<uint32_t> level_grid(std::span<const uint32_t> count, std::span<const uint8_t> shift);
// Row-major cell index (dimension 0 fastest) of leaf `leaf` (block-local indices) at a level.
uint32_t level_cell(std::span<const uint32_t> count, std::span<const uint8_t> shift, std::span<const uint32_t> leaf);
// How many halvings dimension d needs to reach one cell: ⌈log2 count[d]⌉.
uint8_t halvings_to_one(uint32_t count);

// The standard pyramid: every level halves every dimension that still has more than one cell.
std::vector<Shift> uniform_schedule(std::span<const uint32_t> count);
// True when `schedule` starts at one cell, ends at the leaves, and never grows a shift.
bool is_valid_schedule(std::span<const uint32_t> count, std::span<const Shift> schedule);

class LaplacianPyramid {
 public:
  // `leaves` holds one image per sample of the block, row-major over `count` (dimension 0
  // fastest), all of one size.
  static LaplacianPyramid build(std::span<const LevelImage> leaves, std::span<const uint32_t> count,
                                std::span<const Shift> schedule);

  const std::vector<uint32_t>& count() const { return count_; }
  const std::vector<Shift>& schedule() const { return schedule_; }
  size_t level_count() const { return levels_.size(); }
  // Level k's images, one per cell (top level: one image).
  const std::vector<LevelImage>& level(size_t k) const { return levels_[k]; }
  std::vector<LevelImage>& level(size_t k) { return levels_[k]; }
  // Leaves a level-k image contributes to: the samples of its cell (the same for every cell
  // of a level when the counts are powers of two; otherwise edge cells have fewer).
  uint32_t leaves_of(size_t k, uint32_t cell) const;

  // The sum of one image per level at `leaf` (block-local index per dimension).
  LevelImage reconstruct(std::span<const uint32_t> leaf) const;

 private:
  std::vector<uint32_t> count_;
  std::vector<Shift> schedule_;
  std::vector<std::vector<LevelImage>> levels_;  // top first
};

// The sum over levels of the images `image_of(level, cell)` yields at `leaf`: the reconstruction a
// decoder does from its decoded level images.
LevelImage reconstruct_leaf(std::span<const uint32_t> count, std::span<const Shift> schedule,
                            std::span<const uint32_t> leaf,
                            const std::function<const LevelImage&(size_t level, uint32_t cell)>& image_of);

// Greedy choice of an adaptive schedule (thesis 4.3): from the leaves up, every level removes
// as many halvings as the uniform pyramid's level would (so coarser levels keep the same count
// of images), but may take them from any dimensions; of the candidates, the one whose detail
// level plus the uniform pyramid over the rest codes smallest — `coded_bytes` of each image at
// one quantizer, i.e. at equal error — wins.
std::vector<Shift> adaptive_schedule(std::span<const LevelImage> leaves, std::span<const uint32_t> count,
                                     const std::function<size_t(const LevelImage&)>& coded_bytes);

}  // namespace rayfold::codec
