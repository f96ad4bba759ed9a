#pragma once
// Device images (GpuImage): 2D textures with full MIP chains, cube maps, and render attachments.
// The image tracks one layout for all its subresources, which is all Rayfold's passes need.

#include <cstdint>
#include <span>
#include <vector>

#include "engine/gpu/context.h"
#include "engine/image/image.h"

namespace rayfold::gpu {

// floor(log2(max(width, height))) + 1: the length of a full MIP chain.
uint32_t full_mip_count(uint32_t width, uint32_t height);
// Size of level `level` of a chain whose level 0 is `size` (never below 1).
uint32_t mip_size(uint32_t size, uint32_t level);
uint32_t bytes_per_texel(vk::Format format);

struct ImageDesc {
  vk::Format format = vk::Format::eR32G32B32A32Sfloat;
  uint32_t width = 1;
  uint32_t height = 1;
  uint32_t mip_levels = 1;
  bool cube = false;  // six array layers, viewed as a cube map
  vk::ImageUsageFlags usage = vk::ImageUsageFlagBits::eSampled;
};

class GpuImage {
 public:
  GpuImage() = default;
  GpuImage(Context& context, const ImageDesc& desc);
  GpuImage(GpuImage&&) noexcept = default;
  GpuImage& operator=(GpuImage&&) noexcept = default;

  const ImageDesc& desc() const { return desc_; }
  uint32_t layers() const { return desc_.cube ? 6u : 1u; }
  vk::Image handle() const { return *image_; }
  // All levels and layers: a 2D or cube view for sampling.
  vk::ImageView view() const { return *view_; }
  // Level 0, layer 0 as a 2D view: the render-attachment view.
  vk::ImageView attachment_view() const { return *attachment_view_; }
  vk::ImageLayout layout() const { return layout_; }
  vk::ImageAspectFlags aspect() const;

  // Records a barrier moving every subresource to `layout`, ordered after all earlier work.
  void transition(const vk::raii::CommandBuffer& cmd, vk::ImageLayout layout);

  // Records the copy of every level of every layer from `staging` at `offset` (the levels tightly
  // packed one after another, level 0 first, each level's layers in order) and leaves the image
  // ready to sample.
  void record_upload_levels(const vk::raii::CommandBuffer& cmd, vk::Buffer staging, vk::DeviceSize offset = 0);
  // Bytes `staging` must hold for record_upload_levels.
  size_t level_chain_bytes() const;
  // Writes one level of one layer (tightly packed texels) and leaves the image ready to sample.
  void upload_level(Context& context, uint32_t level, uint32_t layer, std::span<const std::byte> texels);
  // An RGBA32F level from an Image of exactly that level's size.
  void upload_level(Context& context, uint32_t level, uint32_t layer, const Image& image);
  std::vector<std::byte> download_level(Context& context, uint32_t level, uint32_t layer);
  Image download_rgba(Context& context, uint32_t level = 0, uint32_t layer = 0);

 private:
  ImageDesc desc_;
  vk::raii::Image image_ = nullptr;
  Allocation allocation_;
  vk::raii::ImageView view_ = nullptr;
  vk::raii::ImageView attachment_view_ = nullptr;
  vk::ImageLayout layout_ = vk::ImageLayout::eUndefined;
};

}  // namespace rayfold::gpu
