#pragma once
// Device memory with a simple sub-allocator: large blocks per memory type, carved first-fit.
// Buffers and images live in separate blocks so bufferImageGranularity never matters.

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include "engine/gpu/vulkan.h"

namespace rayfold::gpu {

class DeviceAllocator;

enum class MemoryUse {
  DeviceLocal,  // fastest for the device; filled by uploads through staging
  Upload,       // host-visible, written by the CPU (staging, uniforms)
  Readback,     // host-visible and preferably cached, read by the CPU
};

// A range of one block. Moves only; returns its range to the allocator when destroyed.
class Allocation {
 public:
  Allocation() = default;
  ~Allocation();
  Allocation(Allocation&& other) noexcept;
  Allocation& operator=(Allocation&& other) noexcept;
  Allocation(const Allocation&) = delete;
  Allocation& operator=(const Allocation&) = delete;

  vk::DeviceMemory memory() const;
  vk::DeviceSize offset() const { return offset_; }
  vk::DeviceSize size() const { return size_; }
  // Host pointer to the start of this range, or null when the memory is not host-visible.
  std::byte* mapped() const { return mapped_; }
  // Makes CPU writes visible to the device (and device writes to the CPU) for non-coherent memory.
  void flush() const;
  void invalidate() const;

 private:
  friend class DeviceAllocator;
  void release();
  std::optional<vk::MappedMemoryRange> non_coherent_range() const;

  DeviceAllocator* owner_ = nullptr;
  uint32_t block_ = 0;
  vk::DeviceSize offset_ = 0;
  vk::DeviceSize size_ = 0;
  std::byte* mapped_ = nullptr;
};

class DeviceAllocator {
 public:
  DeviceAllocator(const vk::raii::Device& device, const vk::raii::PhysicalDevice& physical_device,
                  vk::DeviceSize block_size = 64ull << 20);
  ~DeviceAllocator();
  DeviceAllocator(const DeviceAllocator&) = delete;
  DeviceAllocator& operator=(const DeviceAllocator&) = delete;

  Allocation allocate(const vk::MemoryRequirements& requirements, MemoryUse use, bool linear_resource);

  vk::DeviceSize bytes_in_use() const;
  vk::DeviceSize bytes_reserved() const;  // total of all blocks

 private:
  friend class Allocation;
  struct Range {
    vk::DeviceSize offset;
    vk::DeviceSize size;
  };
  struct Block {
    vk::raii::DeviceMemory memory;
    uint32_t memory_type;
    bool linear;
    bool host_coherent;
    vk::DeviceSize size;
    std::byte* mapped;
    std::vector<Range> free;  // sorted by offset, coalesced
  };

  uint32_t choose_memory_type(uint32_t type_bits, MemoryUse use) const;
  void free_range(uint32_t block, vk::DeviceSize offset, vk::DeviceSize size);

  const vk::raii::Device& device_;
  vk::PhysicalDeviceMemoryProperties properties_;
  vk::DeviceSize block_size_;
  vk::DeviceSize non_coherent_atom_;
  vk::DeviceSize in_use_ = 0;
  std::vector<std::unique_ptr<Block>> blocks_;
  mutable std::mutex mutex_;
};

}  // namespace rayfold::gpu
