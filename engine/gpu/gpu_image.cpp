#include "engine/gpu/gpu_image.h"

#include <algorithm>
#include <bit>
#include <cstring>

#include "engine/core/error.h"
#include "engine/gpu/buffer.h"

namespace rayfold::gpu {

uint32_t full_mip_count(uint32_t width, uint32_t height) {
  return static_cast<uint32_t>(std::bit_width(std::max(width, height)));
}

uint32_t mip_size(uint32_t size, uint32_t level) { return std::max(1u, size >> level); }

uint32_t bytes_per_texel(vk::Format format) {
  switch (format) {
    case vk::Format::eR32G32B32A32Sfloat: return 16;
    case vk::Format::eR32G32B32A32Uint: return 16;
    case vk::Format::eR16G16B16A16Sfloat: return 8;
    case vk::Format::eR32Sfloat:
    case vk::Format::eR32Uint:
    case vk::Format::eD32Sfloat:
    case vk::Format::eR8G8B8A8Unorm:
    case vk::Format::eR8G8B8A8Srgb:
    case vk::Format::eB8G8R8A8Unorm:
    case vk::Format::eB8G8R8A8Srgb: return 4;
    default: throw internal_error("bytes_per_texel: unsupported format {}", vk::to_string(format));
  }
}

vk::ImageAspectFlags GpuImage::aspect() const {
  return desc_.format == vk::Format::eD32Sfloat ? vk::ImageAspectFlagBits::eDepth : vk::ImageAspectFlagBits::eColor;
}

GpuImage::GpuImage(Context& context, const ImageDesc& desc) : desc_(desc) {
  const uint32_t limit = context.info().max_image_dimension_2d;
  if (desc.width == 0 || desc.height == 0 || desc.width > limit || desc.height > limit)
    throw device_error("image size {}x{} outside the device's range 1..{}", desc.width, desc.height, limit);
  if (desc.mip_levels == 0 || desc.mip_levels > full_mip_count(desc.width, desc.height))
    throw internal_error("{} MIP levels requested for a {}x{} image", desc.mip_levels, desc.width, desc.height);
  if (desc.cube && desc.width != desc.height) throw internal_error("cube map faces must be square");

  const vk::ImageUsageFlags usage =
      desc.usage | vk::ImageUsageFlagBits::eTransferSrc | vk::ImageUsageFlagBits::eTransferDst;
  image_ = vk::raii::Image(context.device(),
                           vk::ImageCreateInfo{.flags = desc.cube ? vk::ImageCreateFlagBits::eCubeCompatible
                                                                  : vk::ImageCreateFlags{},
                                               .imageType = vk::ImageType::e2D,
                                               .format = desc.format,
                                               .extent = {desc.width, desc.height, 1},
                                               .mipLevels = desc.mip_levels,
                                               .arrayLayers = layers(),
                                               .samples = vk::SampleCountFlagBits::e1,
                                               .tiling = vk::ImageTiling::eOptimal,
                                               .usage = usage,
                                               .sharingMode = vk::SharingMode::eExclusive,
                                               .initialLayout = vk::ImageLayout::eUndefined});
  allocation_ =
      context.allocator().allocate(image_.getMemoryRequirements(), MemoryUse::DeviceLocal, /*linear_resource=*/false);
  image_.bindMemory(allocation_.memory(), allocation_.offset());

  view_ = vk::raii::ImageView(context.device(),
                              vk::ImageViewCreateInfo{.image = *image_,
                                                      .viewType =
                                                          desc.cube ? vk::ImageViewType::eCube : vk::ImageViewType::e2D,
                                                      .format = desc.format,
                                                      .subresourceRange = {aspect(), 0, desc.mip_levels, 0, layers()}});
  attachment_view_ =
      vk::raii::ImageView(context.device(), vk::ImageViewCreateInfo{.image = *image_,
                                                                    .viewType = vk::ImageViewType::e2D,
                                                                    .format = desc.format,
                                                                    .subresourceRange = {aspect(), 0, 1, 0, 1}});
}

void GpuImage::transition(const vk::raii::CommandBuffer& cmd, vk::ImageLayout layout) {
  // Full barriers: these passes are one-shot, clarity beats the last microsecond here.
  const vk::ImageMemoryBarrier2 barrier{.srcStageMask = vk::PipelineStageFlagBits2::eAllCommands,
                                        .srcAccessMask = vk::AccessFlagBits2::eMemoryWrite,
                                        .dstStageMask = vk::PipelineStageFlagBits2::eAllCommands,
                                        .dstAccessMask =
                                            vk::AccessFlagBits2::eMemoryRead | vk::AccessFlagBits2::eMemoryWrite,
                                        .oldLayout = layout_,
                                        .newLayout = layout,
                                        .srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED,
                                        .dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED,
                                        .image = *image_,
                                        .subresourceRange = {aspect(), 0, desc_.mip_levels, 0, layers()}};
  cmd.pipelineBarrier2(vk::DependencyInfo{.imageMemoryBarrierCount = 1, .pImageMemoryBarriers = &barrier});
  layout_ = layout;
}

size_t GpuImage::level_chain_bytes() const {
  size_t bytes = 0;
  for (uint32_t m = 0; m < desc_.mip_levels; ++m)
    bytes += size_t{mip_size(desc_.width, m)} * mip_size(desc_.height, m) * bytes_per_texel(desc_.format) * layers();
  return bytes;
}

void GpuImage::record_upload_levels(const vk::raii::CommandBuffer& cmd, vk::Buffer staging, vk::DeviceSize offset) {
  std::vector<vk::BufferImageCopy> copies;
  for (uint32_t m = 0; m < desc_.mip_levels; ++m) {
    const uint32_t w = mip_size(desc_.width, m), h = mip_size(desc_.height, m);
    // A level's layers one after another: a cube map's faces in Vulkan's order.
    copies.push_back(vk::BufferImageCopy{.bufferOffset = offset,
                                         .imageSubresource = {aspect(), m, 0, layers()},
                                         .imageExtent = {w, h, 1}});
    offset += vk::DeviceSize{w} * h * bytes_per_texel(desc_.format) * layers();
  }
  transition(cmd, vk::ImageLayout::eTransferDstOptimal);
  cmd.copyBufferToImage(staging, *image_, vk::ImageLayout::eTransferDstOptimal, copies);
  transition(cmd, vk::ImageLayout::eShaderReadOnlyOptimal);
}

void GpuImage::upload_level(Context& context, uint32_t level, uint32_t layer, std::span<const std::byte> texels) {
  const uint32_t w = mip_size(desc_.width, level), h = mip_size(desc_.height, level);
  const size_t expected = size_t{w} * h * bytes_per_texel(desc_.format);
  if (level >= desc_.mip_levels || layer >= layers() || texels.size() != expected)
    throw internal_error("upload to level {} layer {}: {} bytes given, {} expected", level, layer, texels.size(),
                         expected);
  Buffer staging(context, texels.size(), vk::BufferUsageFlagBits::eTransferSrc, MemoryUse::Upload);
  staging.upload(context, texels);
  context.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    transition(cmd, vk::ImageLayout::eTransferDstOptimal);
    cmd.copyBufferToImage(staging.handle(), *image_, vk::ImageLayout::eTransferDstOptimal,
                          vk::BufferImageCopy{.imageSubresource = {aspect(), level, layer, 1},
                                              .imageExtent = {w, h, 1}});
    transition(cmd, vk::ImageLayout::eShaderReadOnlyOptimal);
  });
}

void GpuImage::upload_level(Context& context, uint32_t level, uint32_t layer, const Image& image) {
  if (desc_.format != vk::Format::eR32G32B32A32Sfloat) throw internal_error("Image upload needs an RGBA32F texture");
  upload_level(context, level, layer, std::as_bytes(image.floats()));
}

std::vector<std::byte> GpuImage::download_level(Context& context, uint32_t level, uint32_t layer) {
  const uint32_t w = mip_size(desc_.width, level), h = mip_size(desc_.height, level);
  std::vector<std::byte> texels(size_t{w} * h * bytes_per_texel(desc_.format));
  Buffer staging(context, texels.size(), vk::BufferUsageFlagBits::eTransferDst, MemoryUse::Readback);
  context.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    const vk::ImageLayout previous = layout_ == vk::ImageLayout::eUndefined ? vk::ImageLayout::eGeneral : layout_;
    transition(cmd, vk::ImageLayout::eTransferSrcOptimal);
    cmd.copyImageToBuffer(*image_, vk::ImageLayout::eTransferSrcOptimal, staging.handle(),
                          vk::BufferImageCopy{.imageSubresource = {aspect(), level, layer, 1},
                                              .imageExtent = {w, h, 1}});
    transition(cmd, previous);
    barrier_to_host(cmd);
  });
  staging.download(context, texels);
  return texels;
}

Image GpuImage::download_rgba(Context& context, uint32_t level, uint32_t layer) {
  if (desc_.format != vk::Format::eR32G32B32A32Sfloat) throw internal_error("download_rgba needs an RGBA32F image");
  Image image(static_cast<int>(mip_size(desc_.width, level)), static_cast<int>(mip_size(desc_.height, level)));
  const auto bytes = download_level(context, level, layer);
  std::memcpy(image.floats().data(), bytes.data(), bytes.size());
  return image;
}

}  // namespace rayfold::gpu
