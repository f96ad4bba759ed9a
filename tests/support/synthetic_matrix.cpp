#include "tests/support/synthetic_matrix.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace rayfold::test {
namespace {

void add_bilinear(const TexelLayout& layout, uint32_t level, float u, float v, float scale,
                  std::vector<std::pair<uint32_t, float>>& entries) {
  const uint32_t w = layout.level_width(level), h = layout.level_height(level);
  const float x = u * w - 0.5f, y = v * h - 0.5f;
  const float x0 = std::floor(x), y0 = std::floor(y);
  const float fx = x - x0, fy = y - y0;
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      const float weight = scale * (i ? fx : 1.0f - fx) * (j ? fy : 1.0f - fy);
      if (weight == 0.0f) continue;
      const auto xi = static_cast<uint32_t>(std::clamp(x0 + i, 0.0f, w - 1.0f));
      const auto yi = static_cast<uint32_t>(std::clamp(y0 + j, 0.0f, h - 1.0f));
      entries.emplace_back(layout.column(level, xi, yi), weight);
    }
}

}  // namespace

RenderingMatrix empty_matrix(uint32_t width, uint32_t height) {
  RenderingMatrix a;
  a.texels = TexelLayout::full_chain(width, height);
  a.image_height = 1;
  a.row_start = {0};
  return a;
}

void append_sample_row(RenderingMatrix& a, float u, float v, float lod) {
  const TexelLayout& layout = a.texels;
  lod = std::clamp(lod, 0.0f, static_cast<float>(layout.levels - 1));
  const auto level = std::min(static_cast<uint32_t>(lod), layout.levels - 1);
  const float fraction = lod - static_cast<float>(level);
  std::vector<std::pair<uint32_t, float>> entries;
  add_bilinear(layout, level, u, v, 1.0f - fraction, entries);
  if (fraction > 0.0f && level + 1 < layout.levels) add_bilinear(layout, level + 1, u, v, fraction, entries);
  std::sort(entries.begin(), entries.end());
  for (size_t e = 0; e < entries.size(); ++e) {
    if (e > 0 && entries[e].first == entries[e - 1].first) {
      a.weight.back() += entries[e].second;
      continue;
    }
    a.column.push_back(entries[e].first);
    a.weight.push_back(entries[e].second);
  }
  a.row_start.push_back(static_cast<uint32_t>(a.weight.size()));
  a.row_pixel.push_back(static_cast<uint32_t>(a.row_pixel.size()));
  a.image_width = std::max<uint32_t>(a.image_width, static_cast<uint32_t>(a.row_pixel.size()));
}

RenderingMatrix random_samples(uint32_t size, uint32_t rows, float lod_min, float lod_max, uint32_t seed, float u_max) {
  RenderingMatrix a = empty_matrix(size, size);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  for (uint32_t r = 0; r < rows; ++r) {
    const float u = uniform(rng) * u_max, v = uniform(rng);
    append_sample_row(a, u, v, lod_min + (lod_max - lod_min) * uniform(rng));
  }
  return a;
}

RenderingMatrix texel_centre_samples(uint32_t size, uint32_t per_texel, uint32_t seed) {
  RenderingMatrix a = empty_matrix(size, size);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> jitter(-0.3f, 0.3f), raise(0.0f, 0.3f);
  const TexelLayout& layout = a.texels;
  for (uint32_t level = 0; level < layout.levels; ++level) {
    const uint32_t w = layout.level_width(level), h = layout.level_height(level);
    for (uint32_t y = 0; y < h; ++y)
      for (uint32_t x = 0; x < w; ++x)
        for (uint32_t k = 0; k < per_texel; ++k) {
          const float u = (x + 0.5f + jitter(rng)) / w, v = (y + 0.5f + jitter(rng)) / h;
          append_sample_row(a, u, v, static_cast<float>(level) + raise(rng));
        }
  }
  return a;
}

RenderingMatrix floor_view(uint32_t size, uint32_t image_width, uint32_t image_height, float lod_near, float lod_far) {
  RenderingMatrix a = empty_matrix(size, size);
  a.row_pixel.reserve(size_t{image_width} * image_height);
  for (uint32_t y = 0; y < image_height; ++y) {
    const float t = (y + 0.5f) / image_height;
    for (uint32_t x = 0; x < image_width; ++x)
      append_sample_row(a, (x + 0.5f) / image_width, t, lod_far + (lod_near - lod_far) * t);
  }
  a.image_width = image_width;
  a.image_height = image_height;
  for (size_t r = 0; r < a.row_pixel.size(); ++r) a.row_pixel[r] = static_cast<uint32_t>(r);
  return a;
}

std::vector<glm::vec3> render(const RenderingMatrix& a, std::span<const glm::vec3> x) {
  std::vector<glm::vec3> b(a.rows());
  for (size_t r = 0; r < a.rows(); ++r) {
    glm::dvec3 sum(0.0);
    for (uint32_t e = a.row_start[r]; e < a.row_start[r + 1]; ++e)
      sum += double{a.weight[e]} * glm::dvec3(x[a.column[e]]);
    b[r] = glm::vec3(sum);
  }
  return b;
}

std::vector<glm::vec3> random_texture(uint32_t texels, float low, float high, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uniform(low, high);
  std::vector<glm::vec3> x(texels);
  for (glm::vec3& t : x) t = glm::vec3(uniform(rng), uniform(rng), uniform(rng));
  return x;
}

}  // namespace rayfold::test
