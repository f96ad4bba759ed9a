#include "engine/gpu/chart_mip_chain.h"

#include <algorithm>
#include <bit>

#include "engine/core/error.h"
#include "engine/gpu/gpu_image.h"

namespace rayfold::gpu {
namespace {

// Everything right of and below the used region becomes a copy of the nearest used texel.
void replicate_border(Image& level, int used_w, int used_h) {
  for (int y = 0; y < level.height(); ++y)
    for (int x = 0; x < level.width(); ++x)
      if (x >= used_w || y >= used_h) level.at(x, y) = level.at(std::min(x, used_w - 1), std::min(y, used_h - 1));
}

}  // namespace

uint32_t used_mip_size(uint32_t used, uint32_t level) {
  if (level >= 32) return 1;
  const uint64_t step = uint64_t{1} << level;
  return static_cast<uint32_t>(std::max<uint64_t>(1, (uint64_t{used} + step - 1) / step));
}

std::vector<Image> build_used_region_mips(const Image& level0, uint32_t used_width, uint32_t used_height) {
  const auto width = static_cast<uint32_t>(level0.width()), height = static_cast<uint32_t>(level0.height());
  if (!std::has_single_bit(width) || !std::has_single_bit(height))
    throw internal_error("MIP chain of a {}x{} texture: sides must be powers of two", width, height);
  if (used_width == 0 || used_height == 0 || used_width > width || used_height > height)
    throw internal_error("used region {}x{} of a {}x{} texture", used_width, used_height, width, height);

  std::vector<Image> chain;
  chain.push_back(level0);
  replicate_border(chain[0], int(used_width), int(used_height));
  const uint32_t levels = full_mip_count(width, height);
  for (uint32_t l = 1; l < levels; ++l) {
    const Image& fine = chain[l - 1];
    const int fine_w = int(used_mip_size(used_width, l - 1)), fine_h = int(used_mip_size(used_height, l - 1));
    const int used_w = int(used_mip_size(used_width, l)), used_h = int(used_mip_size(used_height, l));
    Image coarse(int(mip_size(width, l)), int(mip_size(height, l)));
    for (int y = 0; y < used_h; ++y)
      for (int x = 0; x < used_w; ++x) {
        // Indices past the last used texel are clamped onto it: the odd-size extension.
        const int x0 = std::min(2 * x, fine_w - 1), x1 = std::min(2 * x + 1, fine_w - 1);
        const int y0 = std::min(2 * y, fine_h - 1), y1 = std::min(2 * y + 1, fine_h - 1);
        coarse.at(x, y) = 0.25f * (fine.at(x0, y0) + fine.at(x1, y0) + fine.at(x0, y1) + fine.at(x1, y1));
      }
    replicate_border(coarse, used_w, used_h);
    chain.push_back(std::move(coarse));
  }
  return chain;
}

}  // namespace rayfold::gpu
