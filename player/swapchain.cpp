// The swapchain's format, size, image count and composite alpha, from what the surface offers.

#include "player/swapchain.h"

#include <algorithm>

#include "engine/core/error.h"
#include "engine/core/log.h"

namespace rayfold::player {
namespace {

vk::SurfaceFormatKHR choose_format(const std::vector<vk::SurfaceFormatKHR>& formats) {
  for (vk::Format wanted : {vk::Format::eB8G8R8A8Unorm, vk::Format::eR8G8B8A8Unorm})
    for (const auto& f : formats)
      if (f.format == wanted && f.colorSpace == vk::ColorSpaceKHR::eSrgbNonlinear) return f;
  if (formats.empty()) throw device_error("the window surface offers no formats");
  log::warn("the window offers no B8G8R8A8/R8G8B8A8 UNORM format; using {}, which may gamma-encode frames twice",
            vk::to_string(formats.front().format));
  return formats.front();
}

}  // namespace

Swapchain::Swapchain(gpu::Context& context, const vk::raii::SurfaceKHR& surface, vk::Extent2D wanted, bool capture,
                     const Swapchain* old) {
  const auto& physical = context.physical_device();
  const vk::SurfaceCapabilitiesKHR caps = physical.getSurfaceCapabilitiesKHR(*surface);
  const vk::SurfaceFormatKHR format = choose_format(physical.getSurfaceFormatsKHR(*surface));

  // Blits write the display image into it; --capture copies it back out.
  vk::ImageUsageFlags usage = vk::ImageUsageFlagBits::eTransferDst;
  if (capture) usage |= vk::ImageUsageFlagBits::eTransferSrc;
  if ((caps.supportedUsageFlags & usage) != usage)
    throw device_error("the window's swapchain images cannot be {}", vk::to_string(usage));
  if (!(physical.getFormatProperties(format.format).optimalTilingFeatures & vk::FormatFeatureFlagBits::eBlitDst))
    throw device_error("the device cannot blit into {} swapchain images", vk::to_string(format.format));

  // currentExtent is the window's size unless the surface lets the swapchain decide.
  extent_ = caps.currentExtent.width != UINT32_MAX
                ? caps.currentExtent
                : vk::Extent2D{std::clamp(wanted.width, caps.minImageExtent.width, caps.maxImageExtent.width),
                               std::clamp(wanted.height, caps.minImageExtent.height, caps.maxImageExtent.height)};
  format_ = format.format;
  if (extent_.width == 0 || extent_.height == 0) return;  // minimised: nothing to create yet

  uint32_t images = caps.minImageCount + 1;  // one to draw into while the others queue
  if (caps.maxImageCount > 0) images = std::min(images, caps.maxImageCount);
  vk::CompositeAlphaFlagBitsKHR alpha = vk::CompositeAlphaFlagBitsKHR::eOpaque;
  if (!(caps.supportedCompositeAlpha & alpha)) alpha = vk::CompositeAlphaFlagBitsKHR::eInherit;
  swapchain_ = vk::raii::SwapchainKHR(
      context.device(),
      vk::SwapchainCreateInfoKHR{.surface = *surface,
                                 .minImageCount = images,
                                 .imageFormat = format.format,
                                 .imageColorSpace = format.colorSpace,
                                 .imageExtent = extent_,
                                 .imageArrayLayers = 1,
                                 .imageUsage = usage,
                                 .imageSharingMode = vk::SharingMode::eExclusive,
                                 .preTransform = caps.currentTransform,
                                 .compositeAlpha = alpha,
                                 .presentMode = vk::PresentModeKHR::eFifo,  // always there; no tearing
                                 .clipped = VK_TRUE,
                                 .oldSwapchain = old && old->valid() ? *old->swapchain_ : vk::SwapchainKHR{}});
  images_ = swapchain_.getImages();
  log::debug("swapchain {}x{} {}, {} images", extent_.width, extent_.height, vk::to_string(format_), images_.size());
  // Presentation of image i waits on rendered_[i]; it is signalled again only once i has
  // been acquired again, so no semaphore is reused while a present may still wait on it.
  for (size_t i = 0; i < images_.size(); ++i) rendered_.emplace_back(context.device(), vk::SemaphoreCreateInfo{});
}

}  // namespace rayfold::player
