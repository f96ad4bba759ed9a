#pragma once
// The rendering matrix A of one object at one parameter sample
// (docs/design.md, "Rendering matrix and capture"): a row per covered pixel, a column per texel
// of any MIP level, an entry per filter weight the GPU's sampler gave that texel for that pixel.
// Rendering the object with texture x gives b = A·x, with all colour channels sharing A. Stored
// row-compressed, rows and columns ascending.

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/image/image.h"

namespace rayfold {

// The texel columns of a square-or-rectangular texture with a full MIP chain, level 0 first; or
// of a cube map's six faces (Vulkan's order +X, −X, +Y, −Y, +Z, −Z), the faces of each level
// after one another, as the device stores and uploads them.
struct TexelLayout {
  uint32_t width = 0;
  uint32_t height = 0;
  uint32_t levels = 0;
  uint32_t faces = 1;                  // 6 for a cube map
  std::vector<uint32_t> level_offset;  // first column of each level; back() + last level = count

  static TexelLayout full_chain(uint32_t width, uint32_t height);
  static TexelLayout cube_chain(uint32_t size);
  uint32_t level_width(uint32_t level) const;
  uint32_t level_height(uint32_t level) const;
  uint32_t column(uint32_t level, uint32_t x, uint32_t y, uint32_t face = 0) const {
    return level_offset[level] + (face * level_height(level) + y) * level_width(level) + x;
  }
  uint32_t texel_count() const;
};

struct RenderingMatrix {
  uint32_t image_width = 0;  // the pixel grid the rows index
  uint32_t image_height = 0;
  TexelLayout texels;
  std::vector<uint32_t> row_pixel;  // pixel index y·width + x of each row, ascending
  std::vector<uint32_t> row_start;  // CSR: entries of row r are [row_start[r], row_start[r+1])
  std::vector<uint32_t> column;
  std::vector<float> weight;

  size_t rows() const { return row_pixel.size(); }
  size_t nonzeros() const { return weight.size(); }
  // y = A·x for one channel (x has texels.texel_count() values), y per row.
  std::vector<float> multiply(const std::vector<float>& x) const;
  // The same for RGB texels, accumulated in double: how a texture is evaluated on the rows.
  std::vector<glm::vec3> multiply(std::span<const glm::vec3> x) const;
};

// The rows of `a` whose pixel is marked in `keep` (one flag per pixel of a's grid), in order:
// e.g. only the pixels a gold layer's coverage lets constrain the texture.
RenderingMatrix keep_rows(const RenderingMatrix& a, const std::vector<bool>& keep);

// Per level-0 texel (row-major), the finest MIP level a's rows see it through — used itself
// (0), or under a used texel of level l, which box-filters it — with each used texel's block
// grown by `margin` texels each way; kUnseenLevel where no row sees it. A texture traced at
// level 0 needs only the seen texels for A·x to see it whole (the margin holds what the fill of
// off-surface texels draws on beside them), and a texel seen only through level l only as
// finely as that level.
inline constexpr uint8_t kUnseenLevel = 0xff;
std::vector<uint8_t> level0_finest_levels(const RenderingMatrix& a, uint32_t margin);

// The colour of `image` (of a's pixel grid) at every row's pixel: the right-hand side b.
std::vector<glm::vec3> row_values(const RenderingMatrix& a, const Image& image);

}  // namespace rayfold
