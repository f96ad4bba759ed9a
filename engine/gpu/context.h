#pragma once
// The Vulkan instance, the chosen physical device, its logical device and queue, and the
// validation messenger. One Context per process is the normal case; tests make their own.

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/gpu/memory.h"
#include "engine/gpu/vulkan.h"

namespace rayfold::gpu {

// --device auto|cpu|gpu. cpu is lavapipe (llvmpipe); auto prefers a real GPU when present.
enum class DevicePreference { Auto, Cpu, Gpu };
DevicePreference parse_device_preference(std::string_view name);  // throws a usage Error

// Collects what the validation layer says; it outlives the Context so that messages raised
// while the device is destroyed (leaked objects) are still seen.
class ValidationLog {
 public:
  void add(std::string message);
  // Throws an internal Error if anything was reported: programs call it before exiting.
  void require_empty() const;
  size_t count() const;
  std::vector<std::string> messages() const;

 private:
  mutable std::mutex mutex_;
  std::vector<std::string> messages_;
};

struct ContextOptions {
  DevicePreference device = DevicePreference::Auto;
  // Enables VK_LAYER_KHRONOS_validation; RAYFOLD_VALIDATION=1 turns it on as well.
  bool validation = false;
  std::shared_ptr<ValidationLog> validation_log;  // created when null and validation is on
  // Presentation (the player's window): extra instance extensions (the surface ones the window
  // system needs) and, when `presentation` is set, VK_KHR_swapchain on the device and a queue
  // family that this says can present (e.g. glfwGetPhysicalDevicePresentationSupport).
  std::vector<std::string> instance_extensions;
  std::function<bool(vk::Instance, vk::PhysicalDevice, uint32_t queue_family)> presentation;
};

struct DeviceInfo {
  std::string name;
  std::string driver;
  vk::PhysicalDeviceType type;
  uint32_t api_version;
  bool anisotropy = false;
  float max_anisotropy = 1.0f;
  uint64_t max_storage_range = 0;    // bytes one storage binding may cover (128 MiB on lavapipe)
  uint64_t max_allocation_size = 0;  // bytes one vkAllocateMemory may ask for
  uint32_t max_image_dimension_2d = 0;
  uint32_t max_compute_workgroup_invocations = 0;
  float timestamp_period_ns = 0.0f;
  bool is_cpu() const { return type == vk::PhysicalDeviceType::eCpu; }
};

class Context {
 public:
  explicit Context(const ContextOptions& options = {});
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const vk::raii::Instance& instance() const { return instance_; }
  const vk::raii::Device& device() const { return device_; }
  const vk::raii::PhysicalDevice& physical_device() const { return physical_device_; }
  const vk::raii::Queue& queue() const { return queue_; }
  uint32_t queue_family() const { return queue_family_; }
  const DeviceInfo& info() const { return info_; }
  DeviceAllocator& allocator() { return *allocator_; }
  bool validation_enabled() const { return static_cast<bool>(validation_log_); }
  // Null when validation is off.
  const std::shared_ptr<ValidationLog>& validation_log() const { return validation_log_; }

  // Records commands into a fresh primary command buffer, submits it and waits on a fence.
  void submit_and_wait(const std::function<void(const vk::raii::CommandBuffer&)>& record) const;

  // Names of every physical device the instance sees, for `rayfold-play devices`.
  std::vector<DeviceInfo> available_devices() const;

 private:
  std::shared_ptr<ValidationLog> validation_log_;
  vk::raii::Context loader_;
  vk::raii::Instance instance_ = nullptr;
  vk::raii::DebugUtilsMessengerEXT messenger_ = nullptr;
  vk::raii::PhysicalDevice physical_device_ = nullptr;
  vk::raii::Device device_ = nullptr;
  vk::raii::Queue queue_ = nullptr;
  vk::raii::CommandPool command_pool_ = nullptr;
  uint32_t queue_family_ = 0;
  DeviceInfo info_;
  std::unique_ptr<DeviceAllocator> allocator_;
};

}  // namespace rayfold::gpu
