#include "engine/gpu/context.h"

#include <cstdlib>
#include <cstring>

#include "engine/core/error.h"
#include "engine/core/log.h"

namespace rayfold::gpu {
namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

bool env_flag(const char* name) {
  const char* v = std::getenv(name);
  return v && *v && std::strcmp(v, "0") != 0;
}

VKAPI_ATTR VkBool32 VKAPI_CALL on_validation_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                     VkDebugUtilsMessageTypeFlagsEXT,
                                                     const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  auto* log = static_cast<ValidationLog*>(user);
  const char* level = severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT ? "error" : "warning";
  std::string message = std::string("validation ") + level + ": " + (data->pMessage ? data->pMessage : "");
  log::error("{}", message);
  log->add(std::move(message));
  return VK_FALSE;  // never abort the call: the test that caused it fails on the log instead
}

DeviceInfo describe(const vk::raii::PhysicalDevice& device) {
  const auto props = device.getProperties2<vk::PhysicalDeviceProperties2, vk::PhysicalDeviceVulkan11Properties,
                                           vk::PhysicalDeviceVulkan12Properties>();
  const auto& p = props.get<vk::PhysicalDeviceProperties2>().properties;
  const auto& p11 = props.get<vk::PhysicalDeviceVulkan11Properties>();
  const auto& p12 = props.get<vk::PhysicalDeviceVulkan12Properties>();
  DeviceInfo info;
  info.name = p.deviceName.data();
  info.driver = p12.driverInfo.data();
  info.type = p.deviceType;
  info.api_version = p.apiVersion;
  info.anisotropy = device.getFeatures().samplerAnisotropy == VK_TRUE;
  info.max_anisotropy = p.limits.maxSamplerAnisotropy;
  info.max_storage_range = p.limits.maxStorageBufferRange;
  info.max_allocation_size = p11.maxMemoryAllocationSize;
  info.max_image_dimension_2d = p.limits.maxImageDimension2D;
  info.max_compute_workgroup_invocations = p.limits.maxComputeWorkGroupInvocations;
  info.timestamp_period_ns = p.limits.timestampPeriod;
  return info;
}

// Higher is better; negative means unusable for this preference.
int score(const DeviceInfo& info, DevicePreference preference) {
  if (info.api_version < VK_API_VERSION_1_3) return -1;
  const bool cpu = info.is_cpu();
  switch (preference) {
    case DevicePreference::Cpu: return cpu ? 1 : -1;
    case DevicePreference::Gpu:
      if (cpu) return -1;
      return info.type == vk::PhysicalDeviceType::eDiscreteGpu ? 3 : 2;
    case DevicePreference::Auto:
      if (cpu) return 1;
      return info.type == vk::PhysicalDeviceType::eDiscreteGpu ? 3 : 2;
  }
  return -1;
}

const char* preference_name(DevicePreference p) {
  switch (p) {
    case DevicePreference::Auto: return "auto";
    case DevicePreference::Cpu: return "cpu";
    case DevicePreference::Gpu: return "gpu";
  }
  return "?";
}

// The steps of Context::Context, in order.

// --device, unless it is auto and RAYFOLD_DEVICE says otherwise.
DevicePreference device_preference(const ContextOptions& options) {
  DevicePreference preference = options.device;
  if (const char* env = std::getenv("RAYFOLD_DEVICE"); env && *env && preference == DevicePreference::Auto)
    preference = parse_device_preference(env);
  return preference;
}

void require_validation_layer(const vk::raii::Context& loader) {
  bool found = false;
  for (const auto& layer : loader.enumerateInstanceLayerProperties())
    found = found || std::strcmp(layer.layerName.data(), kValidationLayer) == 0;
  if (!found)
    throw device_error("validation requested but {} is not installed (package vulkan-validationlayers)",
                       kValidationLayer);
}

// Warnings and errors of every kind go to `log`.
vk::DebugUtilsMessengerCreateInfoEXT validation_messenger_info(ValidationLog* log) {
  using Severity = vk::DebugUtilsMessageSeverityFlagBitsEXT;
  using Type = vk::DebugUtilsMessageTypeFlagBitsEXT;
  return vk::DebugUtilsMessengerCreateInfoEXT{.messageSeverity = Severity::eWarning | Severity::eError,
                                              .messageType = Type::eGeneral | Type::eValidation | Type::ePerformance,
                                              .pfnUserCallback = on_validation_message,
                                              .pUserData = log};
}

// A Vulkan 1.3 instance with the window system's extensions; with `messenger` (validation on),
// the validation layer and debug utils too.
vk::raii::Instance create_instance(const vk::raii::Context& loader, const std::vector<std::string>& window_extensions,
                                   const vk::DebugUtilsMessengerCreateInfoEXT* messenger) {
  std::vector<const char*> layers;
  std::vector<const char*> extensions;
  if (messenger) {
    layers.push_back(kValidationLayer);
    extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  }
  for (const std::string& e : window_extensions) extensions.push_back(e.c_str());

  const vk::ApplicationInfo app{.pApplicationName = "Rayfold",
                                .applicationVersion = 1,
                                .pEngineName = "Rayfold",
                                .engineVersion = 1,
                                .apiVersion = VK_API_VERSION_1_3};
  // Chaining the messenger info into instance creation also catches messages from
  // vkCreateInstance/vkDestroyInstance themselves.
  vk::InstanceCreateInfo instance_info{.pApplicationInfo = &app,
                                       .enabledLayerCount = static_cast<uint32_t>(layers.size()),
                                       .ppEnabledLayerNames = layers.data(),
                                       .enabledExtensionCount = static_cast<uint32_t>(extensions.size()),
                                       .ppEnabledExtensionNames = extensions.data()};
  if (messenger) instance_info.pNext = messenger;
  return vk::raii::Instance(loader, instance_info);
}

struct ChosenDevice {
  vk::raii::PhysicalDevice device = nullptr;
  DeviceInfo info;
};

// The best-scoring device for the preference.
ChosenDevice choose_physical_device(const vk::raii::Instance& instance, DevicePreference preference) {
  ChosenDevice chosen;
  vk::raii::PhysicalDevices devices(instance);
  int best = -1;
  for (auto& d : devices) {
    const DeviceInfo info = describe(d);
    const int s = score(info, preference);
    if (s > best) {
      best = s;
      chosen.device = std::move(d);
      chosen.info = info;
    }
  }
  if (best < 0) {
    if (preference == DevicePreference::Cpu)
      throw device_error("no CPU Vulkan device (lavapipe) found: install mesa-vulkan-drivers");
    if (preference == DevicePreference::Gpu)
      throw device_error("no Vulkan 1.3 GPU found (try --device cpu for lavapipe)");
    throw device_error("no Vulkan 1.3 device found: install mesa-vulkan-drivers for lavapipe");
  }
  return chosen;
}

// One queue that does graphics, compute and transfer (and presents, for a window): all we need.
uint32_t choose_queue_family(const vk::raii::Instance& instance, const vk::raii::PhysicalDevice& device,
                             const DeviceInfo& info,
                             const std::function<bool(vk::Instance, vk::PhysicalDevice, uint32_t)>& presentation) {
  const auto families = device.getQueueFamilyProperties();
  for (uint32_t i = 0; i < families.size(); ++i) {
    const auto flags = families[i].queueFlags;
    const bool presents = !presentation || presentation(*instance, *device, i);
    if ((flags & vk::QueueFlagBits::eGraphics) && (flags & vk::QueueFlagBits::eCompute) && presents) return i;
  }
  throw device_error("device '{}' has no graphics+compute queue{}", info.name,
                     presentation ? " that can present to the window" : "");
}

// The logical device with the features and extensions the engine uses, one queue of
// `queue_family`; VK_KHR_swapchain too for presentation.
vk::raii::Device create_device(const vk::raii::PhysicalDevice& physical_device, const DeviceInfo& info,
                               uint32_t queue_family, bool presentation) {
  const auto supported = physical_device.getFeatures2<vk::PhysicalDeviceFeatures2, vk::PhysicalDeviceVulkan12Features,
                                                      vk::PhysicalDeviceVulkan13Features>();
  const auto& s13 = supported.get<vk::PhysicalDeviceVulkan13Features>();
  if (!s13.dynamicRendering || !s13.synchronization2)
    throw device_error("device '{}' lacks dynamic rendering or synchronization2", info.name);

  vk::StructureChain<vk::PhysicalDeviceFeatures2, vk::PhysicalDeviceVulkan12Features,
                     vk::PhysicalDeviceVulkan13Features>
      enabled;
  auto& f = enabled.get<vk::PhysicalDeviceFeatures2>().features;
  f.samplerAnisotropy = supported.get<vk::PhysicalDeviceFeatures2>().features.samplerAnisotropy;
  f.shaderInt64 = supported.get<vk::PhysicalDeviceFeatures2>().features.shaderInt64;
  // gl_PrimitiveID in fragment shaders (triangle-ID renders) needs the geometry-shader feature.
  f.geometryShader = supported.get<vk::PhysicalDeviceFeatures2>().features.geometryShader;
  f.fragmentStoresAndAtomics = supported.get<vk::PhysicalDeviceFeatures2>().features.fragmentStoresAndAtomics;
  auto& f12 = enabled.get<vk::PhysicalDeviceVulkan12Features>();
  f12.timelineSemaphore = supported.get<vk::PhysicalDeviceVulkan12Features>().timelineSemaphore;
  f12.scalarBlockLayout = supported.get<vk::PhysicalDeviceVulkan12Features>().scalarBlockLayout;
  f12.hostQueryReset = supported.get<vk::PhysicalDeviceVulkan12Features>().hostQueryReset;
  auto& f13 = enabled.get<vk::PhysicalDeviceVulkan13Features>();
  f13.dynamicRendering = VK_TRUE;
  f13.synchronization2 = VK_TRUE;
  f13.maintenance4 = s13.maintenance4;

  // Push descriptors keep every pass free of descriptor pools; lavapipe and desktop GPUs have them.
  std::vector<const char*> device_extensions = {VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME};
  if (presentation) device_extensions.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  const auto available = physical_device.enumerateDeviceExtensionProperties();
  for (const char* wanted : device_extensions) {
    bool has = false;
    for (const auto& e : available) has = has || std::strcmp(e.extensionName.data(), wanted) == 0;
    if (!has) throw device_error("device '{}' lacks {}", info.name, wanted);
  }

  const float priority = 1.0f;
  const vk::DeviceQueueCreateInfo queue_info{.queueFamilyIndex = queue_family,
                                             .queueCount = 1,
                                             .pQueuePriorities = &priority};
  return vk::raii::Device(physical_device,
                          vk::DeviceCreateInfo{.pNext = &enabled.get<vk::PhysicalDeviceFeatures2>(),
                                               .queueCreateInfoCount = 1,
                                               .pQueueCreateInfos = &queue_info,
                                               .enabledExtensionCount = static_cast<uint32_t>(device_extensions.size()),
                                               .ppEnabledExtensionNames = device_extensions.data()});
}

}  // namespace

DevicePreference parse_device_preference(std::string_view name) {
  if (name == "auto") return DevicePreference::Auto;
  if (name == "cpu") return DevicePreference::Cpu;
  if (name == "gpu") return DevicePreference::Gpu;
  throw usage_error("unknown device '{}' (expected auto, cpu or gpu)", name);
}

void ValidationLog::add(std::string message) {
  std::lock_guard lock(mutex_);
  messages_.push_back(std::move(message));
}

void ValidationLog::require_empty() const {
  if (const size_t n = count(); n > 0)
    throw internal_error("the Vulkan validation layer reported {} problem{} (first: {})", n, n == 1 ? "" : "s",
                         messages().front());
}

size_t ValidationLog::count() const {
  std::lock_guard lock(mutex_);
  return messages_.size();
}

std::vector<std::string> ValidationLog::messages() const {
  std::lock_guard lock(mutex_);
  return messages_;
}

Context::Context(const ContextOptions& options) {
  const DevicePreference preference = device_preference(options);
  const bool validation = options.validation || env_flag("RAYFOLD_VALIDATION");

  try {
    if (validation) {
      require_validation_layer(loader_);
      validation_log_ = options.validation_log ? options.validation_log : std::make_shared<ValidationLog>();
    }
    const vk::DebugUtilsMessengerCreateInfoEXT messenger_info = validation_messenger_info(validation_log_.get());
    instance_ = create_instance(loader_, options.instance_extensions, validation ? &messenger_info : nullptr);
    if (validation) messenger_ = vk::raii::DebugUtilsMessengerEXT(instance_, messenger_info);

    ChosenDevice chosen = choose_physical_device(instance_, preference);
    physical_device_ = std::move(chosen.device);
    info_ = chosen.info;
    queue_family_ = choose_queue_family(instance_, physical_device_, info_, options.presentation);
    device_ = create_device(physical_device_, info_, queue_family_, static_cast<bool>(options.presentation));
    queue_ = vk::raii::Queue(device_, queue_family_, 0);
    command_pool_ =
        vk::raii::CommandPool(device_,
                              vk::CommandPoolCreateInfo{.flags = vk::CommandPoolCreateFlagBits::eResetCommandBuffer,
                                                        .queueFamilyIndex = queue_family_});
    allocator_ = std::make_unique<DeviceAllocator>(device_, physical_device_);
  } catch (const vk::SystemError& e) {
    throw device_error("Vulkan initialisation failed ({} device): {}", preference_name(preference), e.what());
  }
  log::debug("Vulkan device: {} ({}){}", info_.name, info_.driver, validation ? ", validation on" : "");
}

Context::~Context() {
  if (*device_) device_.waitIdle();
}

void Context::submit_and_wait(const std::function<void(const vk::raii::CommandBuffer&)>& record) const {
  vk::raii::CommandBuffers buffers(device_, vk::CommandBufferAllocateInfo{.commandPool = *command_pool_,
                                                                          .level = vk::CommandBufferLevel::ePrimary,
                                                                          .commandBufferCount = 1});
  const vk::raii::CommandBuffer& cmd = buffers[0];
  cmd.begin(vk::CommandBufferBeginInfo{.flags = vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
  record(cmd);
  cmd.end();
  vk::raii::Fence fence(device_, vk::FenceCreateInfo{});
  const vk::CommandBuffer handle = *cmd;
  queue_.submit(vk::SubmitInfo{.commandBufferCount = 1, .pCommandBuffers = &handle}, *fence);
  if (device_.waitForFences(*fence, VK_TRUE, UINT64_MAX) != vk::Result::eSuccess)
    throw device_error("waiting for the device failed");
}

std::vector<DeviceInfo> Context::available_devices() const {
  std::vector<DeviceInfo> result;
  for (const auto& d : vk::raii::PhysicalDevices(instance_)) result.push_back(describe(d));
  return result;
}

}  // namespace rayfold::gpu
