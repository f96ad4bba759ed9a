#pragma once
// A Vulkan buffer with its memory. Host-visible buffers stay mapped; device-local ones are
// filled and read through staging copies (upload / download).

#include <cstring>
#include <span>
#include <vector>

#include "engine/gpu/context.h"

namespace rayfold::gpu {

class Buffer {
 public:
  Buffer() = default;
  Buffer(Context& context, vk::DeviceSize size, vk::BufferUsageFlags usage, MemoryUse memory);
  Buffer(Buffer&&) noexcept = default;
  Buffer& operator=(Buffer&&) noexcept = default;

  vk::Buffer handle() const { return *buffer_; }
  vk::DeviceSize size() const { return size_; }
  bool host_visible() const { return allocation_.mapped() != nullptr; }
  std::byte* mapped() const { return allocation_.mapped(); }
  // Makes what was written through mapped() visible to the device (a no-op on coherent memory).
  void flush() const { allocation_.flush(); }

  // Writes bytes at offset: directly when mapped, otherwise through a staging buffer.
  void upload(Context& context, std::span<const std::byte> bytes, vk::DeviceSize offset = 0);
  void download(Context& context, std::span<std::byte> bytes, vk::DeviceSize offset = 0) const;

  template <typename T>
  void upload(Context& context, std::span<const T> values, vk::DeviceSize offset = 0) {
    upload(context, std::as_bytes(values), offset);
  }
  template <typename T>
  std::vector<T> download(Context& context, size_t count, vk::DeviceSize offset = 0) const {
    std::vector<T> values(count);
    download(context, std::as_writable_bytes(std::span(values)), offset);
    return values;
  }

 private:
  vk::raii::Buffer buffer_ = nullptr;
  Allocation allocation_;
  vk::DeviceSize size_ = 0;
};

// Makes every earlier device write visible to the host once the submission's fence signals.
void barrier_to_host(const vk::raii::CommandBuffer& cmd);
// Orders one compute dispatch's writes before the next dispatch's reads and writes.
void barrier_compute_to_compute(const vk::raii::CommandBuffer& cmd);
// Orders every earlier command's memory writes before every later command's accesses
// (transfers, compute and drawing alike).
void barrier_all(const vk::raii::CommandBuffer& cmd);

// Device-local buffers get these so they can always be staged in and out.
constexpr vk::BufferUsageFlags kTransferBoth =
    vk::BufferUsageFlagBits::eTransferSrc | vk::BufferUsageFlagBits::eTransferDst;

}  // namespace rayfold::gpu
