#include "engine/gpu/buffer.h"

#include "engine/core/error.h"

namespace rayfold::gpu {

void barrier_to_host(const vk::raii::CommandBuffer& cmd) {
  const vk::MemoryBarrier2 barrier{.srcStageMask = vk::PipelineStageFlagBits2::eAllCommands,
                                   .srcAccessMask = vk::AccessFlagBits2::eMemoryWrite,
                                   .dstStageMask = vk::PipelineStageFlagBits2::eHost,
                                   .dstAccessMask = vk::AccessFlagBits2::eHostRead};
  cmd.pipelineBarrier2(vk::DependencyInfo{.memoryBarrierCount = 1, .pMemoryBarriers = &barrier});
}

void barrier_compute_to_compute(const vk::raii::CommandBuffer& cmd) {
  const vk::MemoryBarrier2 barrier{.srcStageMask = vk::PipelineStageFlagBits2::eComputeShader,
                                   .srcAccessMask = vk::AccessFlagBits2::eShaderWrite,
                                   .dstStageMask = vk::PipelineStageFlagBits2::eComputeShader,
                                   .dstAccessMask =
                                       vk::AccessFlagBits2::eShaderRead | vk::AccessFlagBits2::eShaderWrite};
  cmd.pipelineBarrier2(vk::DependencyInfo{.memoryBarrierCount = 1, .pMemoryBarriers = &barrier});
}

void barrier_all(const vk::raii::CommandBuffer& cmd) {
  const vk::MemoryBarrier2 barrier{.srcStageMask = vk::PipelineStageFlagBits2::eAllCommands,
                                   .srcAccessMask = vk::AccessFlagBits2::eMemoryWrite,
                                   .dstStageMask = vk::PipelineStageFlagBits2::eAllCommands,
                                   .dstAccessMask =
                                       vk::AccessFlagBits2::eMemoryRead | vk::AccessFlagBits2::eMemoryWrite};
  cmd.pipelineBarrier2(vk::DependencyInfo{.memoryBarrierCount = 1, .pMemoryBarriers = &barrier});
}

Buffer::Buffer(Context& context, vk::DeviceSize size, vk::BufferUsageFlags usage, MemoryUse memory) : size_(size) {
  if (size == 0) throw internal_error("zero-sized buffer");
  if (memory == MemoryUse::DeviceLocal) usage |= kTransferBoth;
  if ((usage & vk::BufferUsageFlagBits::eStorageBuffer) && size > context.info().max_storage_range)
    throw device_error("a storage buffer of {} MiB exceeds the device's binding limit of {} MiB (chunk it)", size >> 20,
                       context.info().max_storage_range >> 20);
  buffer_ =
      vk::raii::Buffer(context.device(),
                       vk::BufferCreateInfo{.size = size, .usage = usage, .sharingMode = vk::SharingMode::eExclusive});
  allocation_ = context.allocator().allocate(buffer_.getMemoryRequirements(), memory, /*linear_resource=*/true);
  buffer_.bindMemory(allocation_.memory(), allocation_.offset());
}

void Buffer::upload(Context& context, std::span<const std::byte> bytes, vk::DeviceSize offset) {
  if (offset + bytes.size() > size_)
    throw internal_error("upload of {} bytes at {} overruns a {}-byte buffer", bytes.size(), offset, size_);
  if (bytes.empty()) return;
  if (host_visible()) {
    std::memcpy(mapped() + offset, bytes.data(), bytes.size());
    allocation_.flush();
    return;
  }
  Buffer staging(context, bytes.size(), vk::BufferUsageFlagBits::eTransferSrc, MemoryUse::Upload);
  if (!staging.host_visible()) throw internal_error("staging memory is not host-visible");
  staging.upload(context, bytes);
  context.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    cmd.copyBuffer(staging.handle(), handle(),
                   vk::BufferCopy{.srcOffset = 0, .dstOffset = offset, .size = bytes.size()});
  });
}

void Buffer::download(Context& context, std::span<std::byte> bytes, vk::DeviceSize offset) const {
  if (offset + bytes.size() > size_)
    throw internal_error("download of {} bytes at {} overruns a {}-byte buffer", bytes.size(), offset, size_);
  if (bytes.empty()) return;
  if (host_visible()) {
    allocation_.invalidate();
    std::memcpy(bytes.data(), mapped() + offset, bytes.size());
    return;
  }
  Buffer staging(context, bytes.size(), vk::BufferUsageFlagBits::eTransferDst, MemoryUse::Readback);
  if (!staging.host_visible()) throw internal_error("readback memory is not host-visible");
  context.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    cmd.copyBuffer(handle(), staging.handle(),
                   vk::BufferCopy{.srcOffset = offset, .dstOffset = 0, .size = bytes.size()});
    barrier_to_host(cmd);
  });
  staging.download(context, bytes);
}

}  // namespace rayfold::gpu
