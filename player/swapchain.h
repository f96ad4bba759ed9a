#pragma once
// rayfold-play window's swapchain and what is sized with it: FIFO presentation into images the
// player blits its display image onto, and a semaphore per image that its present waits on.
//
// The display image already holds gamma-encoded values, so the swapchain wants a UNORM format
// (B8G8R8A8 or R8G8B8A8) where the values pass to the screen untouched; an SRGB one would
// encode them twice and is taken only when nothing else is offered, with a warning.

#include <cstdint>
#include <vector>

#include "engine/gpu/context.h"

namespace rayfold::player {

class Swapchain {
 public:
  // A swapchain of `wanted` size where the surface lets it choose (else the window's); with
  // `capture` its images can also be copied out. `old`, if valid, is retired in its favour.
  // A minimised window (extent 0) gives an invalid one: nothing to draw into yet.
  Swapchain(gpu::Context& context, const vk::raii::SurfaceKHR& surface, vk::Extent2D wanted, bool capture,
            const Swapchain* old);

  bool valid() const { return static_cast<bool>(*swapchain_); }
  const vk::raii::SwapchainKHR& handle() const { return swapchain_; }
  vk::Extent2D extent() const { return extent_; }
  vk::Format format() const { return format_; }
  bool bgra() const { return format_ == vk::Format::eB8G8R8A8Unorm || format_ == vk::Format::eB8G8R8A8Srgb; }
  vk::Image image(uint32_t i) const { return images_[i]; }
  const vk::raii::Semaphore& rendered(uint32_t i) const { return rendered_[i]; }

 private:
  vk::raii::SwapchainKHR swapchain_ = nullptr;
  vk::Extent2D extent_{};
  vk::Format format_ = vk::Format::eUndefined;
  std::vector<vk::Image> images_;
  std::vector<vk::raii::Semaphore> rendered_;
};

}  // namespace rayfold::player
