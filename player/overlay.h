#pragma once
// The player's text overlay, drawn straight into the swapchain image with copy commands.
// stb_easy_font builds its glyphs from axis-aligned rectangles one pixel thick; each rectangle
// becomes one copy region out of a small buffer of solid colour, so a few hundred glyphs need
// neither a graphics pipeline nor a CPU-side composite of the frame.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"

namespace rayfold::player {

struct TextRect {
  int32_t x = 0, y = 0;
  uint32_t width = 0, height = 0;
};

// The rectangles of `text` ('\n' starts a new line, 12 pixels down at scale 1) with its top left
// at (x, y), every coordinate multiplied by `scale`. Characters outside printable ASCII show as '?'.
std::vector<TextRect> layout_text(std::string_view text, int32_t x, int32_t y, uint32_t scale);

class TextOverlay {
 public:
  explicit TextOverlay(gpu::Context& context);

  // Records copies that draw `lines` in white with a black drop shadow at the top left of
  // `image`, which must be in eTransferDstOptimal with 4-byte texels (any channel order: only
  // black and white are written). Rectangles are clipped to `extent`.
  void record(const vk::raii::CommandBuffer& cmd, vk::Image image, vk::Extent2D extent,
              std::span<const std::string> lines, uint32_t scale) const;

 private:
  gpu::Buffer colours_;  // a kTile × kTile block of black texels, then one of white
};

}  // namespace rayfold::player
