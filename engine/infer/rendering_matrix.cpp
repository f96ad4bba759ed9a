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

TexelLayout TexelLayout::cube_chain(uint32_t size) {
  TexelLayout layout = full_chain(size, size);
  layout.faces = 6;
  for (uint32_t m = 0; m < layout.levels; ++m) layout.level_offset[m] *= 6;
  return layout;
}

uint32_t TexelLayout::level_width(uint32_t level) const { return std::max(1u, width >> level); }
uint32_t TexelLayout::level_height(uint32_t level) const { return std::max(1u, height >> level); }

uint32_t TexelLayout::texel_count() const {
  if (levels == 0) return 0;
  return level_offset.back() + faces * level_width(levels - 1) * level_height(levels - 1);
}

std::vector<uint8_t> level0_finest_levels(const RenderingMatrix& a, uint32_t margin) {
  const TexelLayout& layout = a.texels;
  const uint32_t w = layout.width, h = layout.height;
  std::vector<uint8_t> used_column(layout.texel_count(), 0);
  for (size_t e = 0; e < a.nonzeros(); ++e)
    if (a.weight[e] != 0.0f) used_column[a.column[e]] = 1;
  std::vector<uint8_t> finest(size_t{w} * h, kUnseenLevel);
  // Coarsest level first, so finer ones overwrite. Each level's used texels mark their level-0
  // blocks, grown by the margin, as rectangles in a 2D difference array; a prefix sum then
  // says which texels any of them covers.
  std::vector<int32_t> delta(size_t{w + 1} * (h + 1));
  for (uint32_t l = layout.levels; l-- > 0;) {
    std::fill(delta.begin(), delta.end(), 0);
    bool any = false;
    const uint32_t lw = layout.level_width(l), lh = layout.level_height(l);
    for (uint32_t y = 0; y < lh; ++y)
      for (uint32_t x = 0; x < lw; ++x) {
        if (!used_column[layout.column(l, x, y)]) continue;
        any = true;
        const uint64_t x0 = uint64_t{x} * w / lw, x1 = uint64_t{x + 1} * w / lw;
        const uint64_t y0 = uint64_t{y} * h / lh, y1 = uint64_t{y + 1} * h / lh;
        const auto gx0 = static_cast<uint32_t>(x0 > margin ? x0 - margin : 0);
        const auto gy0 = static_cast<uint32_t>(y0 > margin ? y0 - margin : 0);
        const auto gx1 = static_cast<uint32_t>(std::min<uint64_t>(w, x1 + margin));
        const auto gy1 = static_cast<uint32_t>(std::min<uint64_t>(h, y1 + margin));
        delta[size_t{gy0} * (w + 1) + gx0] += 1;
        delta[size_t{gy0} * (w + 1) + gx1] -= 1;
        delta[size_t{gy1} * (w + 1) + gx0] -= 1;
        delta[size_t{gy1} * (w + 1) + gx1] += 1;
      }
    if (!any) continue;
    for (uint32_t y = 0; y <= h; ++y)
      for (uint32_t x = 0; x <= w; ++x) {
        int32_t& d = delta[size_t{y} * (w + 1) + x];
        if (x > 0) d += delta[size_t{y} * (w + 1) + x - 1];
        if (y > 0) d += delta[size_t{y - 1} * (w + 1) + x];
        if (x > 0 && y > 0) d -= delta[size_t{y - 1} * (w + 1) + x - 1];
      }
    for (uint32_t y = 0; y < h; ++y)
      for (uint32_t x = 0; x < w; ++x)
        if (delta[size_t{y} * (w + 1) + x] > 0) finest[size_t{y} * w + x] = static_cast<uint8_t>(l);
  }
  return finest;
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
  // Sized first: grown by doubling, these arrays of millions of entries were copied again and again.
  size_t rows = 0, entries = 0;
  for (size_t r = 0; r < a.rows(); ++r)
    if (keep[a.row_pixel[r]]) ++rows, entries += a.row_start[r + 1] - a.row_start[r];
  out.row_pixel.reserve(rows);
  out.row_start.reserve(rows + 1);
  out.column.reserve(entries);
  out.weight.reserve(entries);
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
