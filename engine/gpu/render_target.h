#pragma once
// An offscreen framebuffer for dynamic rendering: float or integer colour attachments and an
// optional D32 depth buffer, read back to the CPU after the pass.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "engine/gpu/gpu_image.h"

namespace rayfold::gpu {

class RenderTarget {
 public:
  RenderTarget(Context& context, uint32_t width, uint32_t height, std::vector<vk::Format> color_formats,
               bool depth = true);

  uint32_t width() const { return width_; }
  uint32_t height() const { return height_; }
  const std::vector<vk::Format>& color_formats() const { return color_formats_; }
  vk::Format depth_format() const { return depth_ ? vk::Format::eD32Sfloat : vk::Format::eUndefined; }
  GpuImage& color(size_t index) { return colors_[index]; }
  GpuImage& depth();

  // Clears every attachment (colours to `clear`, integer targets to 0, depth to 1) and begins rendering.
  void begin(const vk::raii::CommandBuffer& cmd, std::array<float, 4> clear = {0, 0, 0, 0});
  // Ends rendering and leaves the attachments ready to be read or sampled.
  void end(const vk::raii::CommandBuffer& cmd);
  // Begin a pass that keeps the current contents.
  void resume(const vk::raii::CommandBuffer& cmd);
  // Clears the colours but keeps depth: passes drawn against a depth pre-pass. With `area`, only
  // that rectangle is cleared and drawn; the rest keeps what it held.
  void begin_over_depth(const vk::raii::CommandBuffer& cmd, std::array<float, 4> clear = {0, 0, 0, 0},
                        std::optional<vk::Rect2D> area = std::nullopt);

  Image read_rgba(Context& context, size_t index);
  std::vector<uint32_t> read_uint(Context& context, size_t index);
  std::vector<float> read_depth(Context& context);

 private:
  void begin_rendering(const vk::raii::CommandBuffer& cmd, bool clear_colors, bool clear_depth,
                       std::array<float, 4> clear_color, std::optional<vk::Rect2D> area = std::nullopt);

  uint32_t width_;
  uint32_t height_;
  std::vector<vk::Format> color_formats_;
  std::vector<GpuImage> colors_;
  std::optional<GpuImage> depth_;
};

}  // namespace rayfold::gpu
