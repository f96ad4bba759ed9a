#include "engine/infer/rendering_matrix.h"

#include <algorithm>

#include "engine/core/error.h"

namespace rayfold {

TexelLayout TexelLayout::full_chain(uint32_t width, uint32_t height) {
  TexelLayout layout;
  layout.width = width;
  layout.height = height;
  layout.levels = 0;
  uint32_t offset = 0;
  for (uint32_t w = width, h = height;; w = std::max(1u, w / 2), h = std::max(1u, h / 2)) {
    layout.level_offset.push_back(offset);
    offset += w * h;
    ++layout.levels;
    if (w == 1 && h == 1) break;
  }
  return layout;
}

uint32_t TexelLayout::level_width(uint32_t level) const { return std::max(1u, width >> level); }
uint32_t TexelLayout::level_height(uint32_t level) const { return std::max(1u, height >> level); }

uint32_t TexelLayout::texel_count() const {
  if (levels == 0) return 0;
  return level_offset.back() + level_width(levels - 1) * level_height(levels - 1);
}

std::vector<float> RenderingMatrix::multiply(const std::vector<float>& x) const {
  if (x.size() != texels.texel_count()) throw internal_error("A·x with {} values for {} texels", x.size(), texels.texel_count());
  std::vector<float> y(rows(), 0.0f);
  for (size_t r = 0; r < rows(); ++r) {
    double sum = 0.0;
    for (uint32_t e = row_start[r]; e < row_start[r + 1]; ++e) sum += double{weight[e]} * x[column[e]];
    y[r] = static_cast<float>(sum);
  }
  return y;
}

}  // namespace rayfold
