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
  if (x.size() != texels.texel_count())
    throw internal_error("A·x with {} values for {} texels", x.size(), texels.texel_count());
  std::vector<float> y(rows(), 0.0f);
  for (size_t r = 0; r < rows(); ++r) {
    double sum = 0.0;
    for (uint32_t e = row_start[r]; e < row_start[r + 1]; ++e) sum += double{weight[e]} * x[column[e]];
    y[r] = static_cast<float>(sum);
  }
  return y;
}

std::vector<glm::vec3> RenderingMatrix::multiply(std::span<const glm::vec3> x) const {
  if (x.size() != texels.texel_count())
    throw internal_error("A·x with {} texels for {}", x.size(), texels.texel_count());
  std::vector<glm::vec3> y(rows());
  for (size_t r = 0; r < rows(); ++r) {
    glm::dvec3 sum(0.0);
    for (uint32_t e = row_start[r]; e < row_start[r + 1]; ++e) sum += double{weight[e]} * glm::dvec3(x[column[e]]);
    y[r] = glm::vec3(sum);
  }
  return y;
}

RenderingMatrix keep_rows(const RenderingMatrix& a, const std::vector<bool>& keep) {
  if (keep.size() != size_t{a.image_width} * a.image_height)
    throw internal_error("row mask of {} pixels for a {}x{} matrix", keep.size(), a.image_width, a.image_height);
  RenderingMatrix out;
  out.image_width = a.image_width;
  out.image_height = a.image_height;
  out.texels = a.texels;
  out.row_start.push_back(0);
  for (size_t r = 0; r < a.rows(); ++r) {
    if (!keep[a.row_pixel[r]]) continue;
    out.row_pixel.push_back(a.row_pixel[r]);
    out.column.insert(out.column.end(), a.column.begin() + a.row_start[r], a.column.begin() + a.row_start[r + 1]);
    out.weight.insert(out.weight.end(), a.weight.begin() + a.row_start[r], a.weight.begin() + a.row_start[r + 1]);
    out.row_start.push_back(static_cast<uint32_t>(out.weight.size()));
  }
  return out;
}

std::vector<glm::vec3> row_values(const RenderingMatrix& a, const Image& image) {
  if (image.width() != static_cast<int>(a.image_width) || image.height() != static_cast<int>(a.image_height))
    throw internal_error("{}x{} image for a {}x{} matrix", image.width(), image.height(), a.image_width,
                         a.image_height);
  std::vector<glm::vec3> b(a.rows());
  for (size_t r = 0; r < a.rows(); ++r) b[r] = glm::vec3(image.pixels()[a.row_pixel[r]]);
  return b;
}

}  // namespace rayfold
