#include "player/overlay.h"

#include <algorithm>
#include <array>
#include <cmath>  // stb_easy_font uses ceil() without including it

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"  // the header's helpers we do not call
#endif
#include <stb/stb_easy_font.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace rayfold::player {
namespace {

// Glyph segments are 1 × (at most 7) pixels at scale 1, so one tile covers any of them up to
// scale 4; larger rectangles are copied tile by tile anyway.
constexpr uint32_t kTile = 32;
constexpr vk::DeviceSize kTileBytes = vk::DeviceSize{kTile} * kTile * 4;

// stb_easy_font's vertex: position, an unused z, and a colour we ignore.
struct Vertex {
  float x, y, z;
  uint8_t colour[4];
};
static_assert(sizeof(Vertex) == 16);

}  // namespace

std::vector<TextRect> layout_text(std::string_view text, int32_t x, int32_t y, uint32_t scale) {
  std::string printable(text);
  for (char& c : printable)
    if (c != '\n' && (c < 32 || c > 126)) c = '?';

  // About 40 quads a character is the most any glyph takes.
  std::vector<Vertex> vertices(printable.size() * 40 * 4 + 4);
  const int quads = stb_easy_font_print(0, 0, printable.data(), nullptr, vertices.data(),
                                        static_cast<int>(vertices.size() * sizeof(Vertex)));
  std::vector<TextRect> rects;
  rects.reserve(static_cast<size_t>(quads));
  const auto s = static_cast<int32_t>(scale);
  for (int q = 0; q < quads; ++q) {
    // Corners 0 and 2 of each quad are its top left and bottom right, on the integer grid.
    const Vertex& a = vertices[static_cast<size_t>(q) * 4];
    const Vertex& b = vertices[static_cast<size_t>(q) * 4 + 2];
    const auto x0 = static_cast<int32_t>(std::lround(a.x)), y0 = static_cast<int32_t>(std::lround(a.y));
    const auto x1 = static_cast<int32_t>(std::lround(b.x)), y1 = static_cast<int32_t>(std::lround(b.y));
    rects.push_back(
        {x + x0 * s, y + y0 * s, static_cast<uint32_t>((x1 - x0) * s), static_cast<uint32_t>((y1 - y0) * s)});
  }
  return rects;
}

TextOverlay::TextOverlay(gpu::Context& context)
    : colours_(context, 2 * kTileBytes, vk::BufferUsageFlagBits::eTransferSrc, gpu::MemoryUse::Upload) {
  std::vector<uint8_t> texels(2 * kTileBytes, 0);
  // Black with opaque alpha, then white: the same bytes in RGBA and BGRA order.
  for (size_t i = 0; i < texels.size(); i += 4) {
    const uint8_t v = i < kTileBytes ? 0 : 255;
    texels[i] = texels[i + 1] = texels[i + 2] = v;
    texels[i + 3] = 255;
  }
  colours_.upload(context, std::span<const uint8_t>(texels));
}

void TextOverlay::record(const vk::raii::CommandBuffer& cmd, vk::Image image, vk::Extent2D extent,
                         std::span<const std::string> lines, uint32_t scale) const {
  std::string text;
  for (const std::string& line : lines) text += line + '\n';
  const auto margin = static_cast<int32_t>(4 * scale);
  const std::vector<TextRect> glyphs = layout_text(text, margin, margin, scale);

  std::vector<vk::BufferImageCopy> regions;
  const auto add = [&](TextRect r, vk::DeviceSize colour_offset) {
    // Clip to the image, then cut into tiles the colour block can cover.
    const int32_t x0 = std::max(r.x, 0), y0 = std::max(r.y, 0);
    const int32_t x1 = std::min(r.x + static_cast<int32_t>(r.width), static_cast<int32_t>(extent.width));
    const int32_t y1 = std::min(r.y + static_cast<int32_t>(r.height), static_cast<int32_t>(extent.height));
    for (int32_t ty = y0; ty < y1; ty += static_cast<int32_t>(kTile))
      for (int32_t tx = x0; tx < x1; tx += static_cast<int32_t>(kTile))
        regions.push_back(
            vk::BufferImageCopy{.bufferOffset = colour_offset,
                                .bufferRowLength = kTile,
                                .bufferImageHeight = kTile,
                                .imageSubresource = {vk::ImageAspectFlagBits::eColor, 0, 0, 1},
                                .imageOffset = {tx, ty, 0},
                                .imageExtent = {static_cast<uint32_t>(std::min<int32_t>(x1 - tx, kTile)),
                                                static_cast<uint32_t>(std::min<int32_t>(y1 - ty, kTile)), 1}});
  };
  // All shadows first, then all glyphs: copies in one command may not overlap each other's
  // destination (the order of overlapping regions is undefined), so they go in two commands.
  for (TextRect r : glyphs)
    add({r.x + static_cast<int32_t>(scale), r.y + static_cast<int32_t>(scale), r.width, r.height}, 0);
  const size_t shadows = regions.size();
  for (const TextRect& r : glyphs) add(r, kTileBytes);

  const auto copy = [&](std::span<const vk::BufferImageCopy> part) {
    if (!part.empty()) cmd.copyBufferToImage(colours_.handle(), image, vk::ImageLayout::eTransferDstOptimal, part);
  };
  copy(std::span(regions).first(shadows));
  // The glyphs overwrite shadow texels the first copy wrote: a transfer write-after-write.
  const vk::MemoryBarrier2 between{.srcStageMask = vk::PipelineStageFlagBits2::eCopy,
                                   .srcAccessMask = vk::AccessFlagBits2::eTransferWrite,
                                   .dstStageMask = vk::PipelineStageFlagBits2::eCopy,
                                   .dstAccessMask = vk::AccessFlagBits2::eTransferWrite};
  cmd.pipelineBarrier2(vk::DependencyInfo{.memoryBarrierCount = 1, .pMemoryBarriers = &between});
  copy(std::span(regions).subspan(shadows));
}

}  // namespace rayfold::player
