#include "engine/infer/forward_mapping.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "engine/core/error.h"

namespace rayfold {
namespace {

double lanczos(double x, int a) {
  x = std::abs(x);
  if (x < 1e-9) return 1.0;
  if (x >= a) return 0.0;
  const double px = std::numbers::pi * x;
  return a * std::sin(px) * std::sin(px / a) / (px * px);
}

// Level `to` (half size) from level `from` by averaging the defined texels of each 2×2 block
// (alpha = fraction defined, colour premultiplied by it while averaging).
void downsample(const std::vector<glm::vec4>& texels, const TexelLayout& layout, uint32_t from,
                std::vector<glm::vec4>& out, uint32_t to) {
  const uint32_t fw = layout.level_width(from), fh = layout.level_height(from);
  const uint32_t tw = layout.level_width(to), th = layout.level_height(to);
  for (uint32_t y = 0; y < th; ++y)
    for (uint32_t x = 0; x < tw; ++x) {
      glm::dvec4 sum(0.0);
      int n = 0;
      for (uint32_t dy = 0; dy < 2; ++dy)
        for (uint32_t dx = 0; dx < 2; ++dx) {
          const uint32_t sx = std::min(fw - 1, 2 * x + dx), sy = std::min(fh - 1, 2 * y + dy);
          const glm::vec4 t = texels[layout.column(from, sx, sy)];
          sum += glm::dvec4(glm::dvec3(t) * double(t.w), t.w);
          ++n;
        }
      const double a = sum.w / n;
      out[layout.column(to, x, y)] = a > 0 ? glm::vec4(glm::dvec3(sum) / sum.w, a) : glm::vec4(0.0f);
    }
}

}  // namespace

void fill_and_build_mips(std::vector<glm::vec4>& texels, const TexelLayout& layout) {
  if (texels.size() != layout.texel_count()) throw internal_error("texel count mismatch");
  // Pull: a pyramid of partially defined levels. Push: fill each level's holes from the next.
  std::vector<glm::vec4> pyramid = texels;
  for (uint32_t l = 1; l < layout.levels; ++l) downsample(pyramid, layout, l - 1, pyramid, l);
  for (int l = static_cast<int>(layout.levels) - 2; l >= 0; --l) {
    const auto level = static_cast<uint32_t>(l);
    for (uint32_t y = 0; y < layout.level_height(level); ++y)
      for (uint32_t x = 0; x < layout.level_width(level); ++x) {
        glm::vec4& t = pyramid[layout.column(level, x, y)];
        const glm::vec4 coarse = pyramid[layout.column(level + 1, std::min(x / 2, layout.level_width(level + 1) - 1),
                                                       std::min(y / 2, layout.level_height(level + 1) - 1))];
        const float a = std::clamp(t.w, 0.0f, 1.0f);
        t = glm::vec4(glm::vec3(t) * a + glm::vec3(coarse) * (1 - a), coarse.w > 0 || a > 0 ? 1.0f : 0.0f);
      }
  }
  // Level 0 is now complete; the coarser levels are its box-filtered versions.
  for (uint32_t x = 0; x < layout.level_width(0) * layout.level_height(0); ++x)
    texels[x] = glm::vec4(glm::vec3(pyramid[x]), 1.0f);
  for (uint32_t l = 1; l < layout.levels; ++l) downsample(texels, layout, l - 1, texels, l);
}

std::vector<glm::vec4> forward_map(const RenderingMatrix& A, const Image& segmented, const TexelLayout& layout,
                                   const ForwardMappingSettings& settings) {
  const ForwardView view{&A, &segmented};
  return forward_map(std::span(&view, 1), layout, settings);
}

std::vector<glm::vec4> forward_map(std::span<const ForwardView> views, const TexelLayout& layout,
                                   const ForwardMappingSettings& settings) {
  const uint32_t level0 = layout.level_width(0) * layout.level_height(0);
  std::vector<glm::dvec4> combined(level0, glm::dvec4(0.0));  // colour·w, w over the views
  const int a = settings.lanczos_lobes;
  for (const ForwardView& view : views) {
    const RenderingMatrix& A = *view.bilinear;
    const Image& segmented = *view.segmented;
    // Where each level-0 texel lands: the weight-averaged centre of the pixels it feeds.
    std::vector<glm::dvec3> landing(level0, glm::dvec3(0.0));  // x·w, y·w, w
    for (size_t r = 0; r < A.rows(); ++r) {
      const double px = A.row_pixel[r] % A.image_width + 0.5, py = A.row_pixel[r] / A.image_width + 0.5;
      for (uint32_t e = A.row_start[r]; e < A.row_start[r + 1]; ++e)
        if (A.column[e] < level0) landing[A.column[e]] += glm::dvec3(px, py, 1.0) * double(A.weight[e]);
    }
    for (uint32_t t = 0; t < level0; ++t) {
      if (landing[t].z <= 0) continue;
      const glm::dvec2 p = glm::dvec2(landing[t]) / landing[t].z;
      glm::dvec3 sum(0.0);
      double weight = 0;
      for (int y = int(std::floor(p.y - a)); y <= int(std::ceil(p.y + a)); ++y)
        for (int x = int(std::floor(p.x - a)); x <= int(std::ceil(p.x + a)); ++x) {
          if (x < 0 || y < 0 || x >= segmented.width() || y >= segmented.height()) continue;
          const glm::vec4 v = segmented.at(x, y);
          if (v.w <= 0) continue;
          const double w = lanczos(x + 0.5 - p.x, a) * lanczos(y + 0.5 - p.y, a);
          sum += w * glm::dvec3(v);
          weight += w;
        }
      // Lanczos lobes are negative in places; a texel with no positive support stays a hole.
      if (weight > 1e-6) combined[t] += glm::dvec4(sum / weight * landing[t].z, landing[t].z);
    }
  }
  std::vector<glm::vec4> texels(layout.texel_count(), glm::vec4(0.0f));
  for (uint32_t t = 0; t < level0; ++t)
    if (combined[t].w > 0) texels[t] = glm::vec4(glm::vec3(glm::dvec3(combined[t]) / combined[t].w), 1.0f);
  fill_and_build_mips(texels, layout);
  return texels;
}

}  // namespace rayfold
