#include "engine/gpu/memory.h"

#include <algorithm>
#include <optional>
#include <utility>

#include "engine/core/error.h"

namespace rayfold::gpu {
namespace {

vk::DeviceSize align_up(vk::DeviceSize value, vk::DeviceSize alignment) {
  return (value + alignment - 1) / alignment * alignment;
}

}  // namespace

Allocation::~Allocation() { release(); }

Allocation::Allocation(Allocation&& other) noexcept { *this = std::move(other); }

Allocation& Allocation::operator=(Allocation&& other) noexcept {
  if (this != &other) {
    release();
    owner_ = std::exchange(other.owner_, nullptr);
    block_ = other.block_;
    offset_ = other.offset_;
    size_ = other.size_;
    mapped_ = std::exchange(other.mapped_, nullptr);
  }
  return *this;
}

void Allocation::release() {
  if (owner_) owner_->free_range(block_, offset_, size_);
  owner_ = nullptr;
  mapped_ = nullptr;
}

vk::DeviceMemory Allocation::memory() const { return *owner_->blocks_[block_]->memory; }

// The atom-aligned range of the block that covers this allocation, or nothing when the
// memory is coherent (or not mapped) and needs no flush or invalidate.
std::optional<vk::MappedMemoryRange> Allocation::non_coherent_range() const {
  const auto& block = *owner_->blocks_[block_];
  if (block.host_coherent || !mapped_) return std::nullopt;
  const vk::DeviceSize atom = owner_->non_coherent_atom_;
  const vk::DeviceSize begin = offset_ / atom * atom;
  const vk::DeviceSize end = std::min(block.size, align_up(offset_ + size_, atom));
  return vk::MappedMemoryRange{.memory = *block.memory, .offset = begin, .size = end - begin};
}

void Allocation::flush() const {
  if (const auto range = non_coherent_range()) owner_->device_.flushMappedMemoryRanges(*range);
}

void Allocation::invalidate() const {
  if (const auto range = non_coherent_range()) owner_->device_.invalidateMappedMemoryRanges(*range);
}

DeviceAllocator::DeviceAllocator(const vk::raii::Device& device, const vk::raii::PhysicalDevice& physical_device,
                                 vk::DeviceSize block_size)
    : device_(device),
      properties_(physical_device.getMemoryProperties()),
      block_size_(block_size),
      non_coherent_atom_(physical_device.getProperties().limits.nonCoherentAtomSize) {}

DeviceAllocator::~DeviceAllocator() = default;

uint32_t DeviceAllocator::choose_memory_type(uint32_t type_bits, MemoryUse use) const {
  using F = vk::MemoryPropertyFlagBits;
  // Preferred flags first, then the minimum that still works.
  std::vector<vk::MemoryPropertyFlags> wishes;
  switch (use) {
    case MemoryUse::DeviceLocal: wishes = {F::eDeviceLocal, {}}; break;
    case MemoryUse::Upload: wishes = {F::eHostVisible | F::eHostCoherent, F::eHostVisible}; break;
    case MemoryUse::Readback:
      wishes = {F::eHostVisible | F::eHostCached | F::eHostCoherent, F::eHostVisible | F::eHostCached, F::eHostVisible};
      break;
  }
  for (const auto& wish : wishes)
    for (uint32_t i = 0; i < properties_.memoryTypeCount; ++i)
      if ((type_bits & (1u << i)) && (properties_.memoryTypes[i].propertyFlags & wish) == wish) return i;
  throw device_error("no Vulkan memory type suits this resource");
}

Allocation DeviceAllocator::allocate(const vk::MemoryRequirements& requirements, MemoryUse use, bool linear_resource) {
  const uint32_t type = choose_memory_type(requirements.memoryTypeBits, use);
  // Aligning to the non-coherent atom lets flush/invalidate round outwards without touching neighbours.
  const vk::DeviceSize alignment = std::max<vk::DeviceSize>(requirements.alignment, non_coherent_atom_);
  const vk::DeviceSize size = align_up(requirements.size, alignment);

  std::lock_guard lock(mutex_);
  auto carve = [&](uint32_t b) -> std::optional<Allocation> {
    Block& block = *blocks_[b];
    for (size_t r = 0; r < block.free.size(); ++r) {
      Range& range = block.free[r];
      const vk::DeviceSize start = align_up(range.offset, alignment);
      if (start + size > range.offset + range.size) continue;
      // Split the free range into [range.offset, start) and [start+size, end).
      const Range before{range.offset, start - range.offset};
      const Range after{start + size, range.offset + range.size - (start + size)};
      block.free.erase(block.free.begin() + static_cast<std::ptrdiff_t>(r));
      auto at = block.free.begin() + static_cast<std::ptrdiff_t>(r);
      if (after.size) at = block.free.insert(at, after);
      if (before.size) block.free.insert(at, before);
      Allocation a;
      a.owner_ = this;
      a.block_ = b;
      a.offset_ = start;
      a.size_ = size;
      a.mapped_ = block.mapped ? block.mapped + start : nullptr;
      in_use_ += size;
      return a;
    }
    return std::nullopt;
  };

  for (uint32_t b = 0; b < blocks_.size(); ++b) {
    const Block& block = *blocks_[b];
    if (block.memory_type != type || block.linear != linear_resource) continue;
    if (auto a = carve(b)) return std::move(*a);
  }

  // A resource larger than the block size gets a block of its own.
  const vk::DeviceSize new_size = std::max(block_size_, size);
  vk::raii::DeviceMemory memory = nullptr;
  try {
    memory =
        vk::raii::DeviceMemory(device_, vk::MemoryAllocateInfo{.allocationSize = new_size, .memoryTypeIndex = type});
  } catch (const vk::SystemError& e) {
    throw device_error("cannot allocate {} MiB of device memory: {}", new_size >> 20, e.what());
  }
  // Every host-visible block stays mapped, whatever it was first allocated for: on unified
  // memory (lavapipe, integrated GPUs) device-local resources are then written directly.
  const auto flags = properties_.memoryTypes[type].propertyFlags;
  std::byte* mapped = flags & vk::MemoryPropertyFlagBits::eHostVisible
                          ? static_cast<std::byte*>(memory.mapMemory(0, VK_WHOLE_SIZE))
                          : nullptr;
  blocks_.push_back(std::make_unique<Block>(Block{
      .memory = std::move(memory),
      .memory_type = type,
      .linear = linear_resource,
      .host_coherent = static_cast<bool>(flags & vk::MemoryPropertyFlagBits::eHostCoherent),
      .size = new_size,
      .mapped = mapped,
      .free = {Range{0, new_size}},
  }));
  return std::move(*carve(static_cast<uint32_t>(blocks_.size() - 1)));
}

void DeviceAllocator::free_range(uint32_t b, vk::DeviceSize offset, vk::DeviceSize size) {
  std::lock_guard lock(mutex_);
  auto& free = blocks_[b]->free;
  auto at =
      std::lower_bound(free.begin(), free.end(), offset, [](const Range& r, vk::DeviceSize o) { return r.offset < o; });
  at = free.insert(at, Range{offset, size});
  // Coalesce with the neighbours so the block does not fragment into slivers.
  if (at + 1 != free.end() && at->offset + at->size == (at + 1)->offset) {
    at->size += (at + 1)->size;
    free.erase(at + 1);
  }
  if (at != free.begin() && (at - 1)->offset + (at - 1)->size == at->offset) {
    (at - 1)->size += at->size;
    free.erase(at);
  }
  in_use_ -= size;
}

vk::DeviceSize DeviceAllocator::bytes_in_use() const {
  std::lock_guard lock(mutex_);
  return in_use_;
}

vk::DeviceSize DeviceAllocator::bytes_reserved() const {
  std::lock_guard lock(mutex_);
  vk::DeviceSize total = 0;
  for (const auto& b : blocks_) total += b->size;
  return total;
}

}  // namespace rayfold::gpu
