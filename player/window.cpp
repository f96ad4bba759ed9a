// rayfold-play's window: GLFW for the window and input, a FIFO swapchain, and per frame
//   Player::render  →  blit display_image() onto the acquired image  →  overlay  →  present.
//
// Controls (also printed at start):
//   Left / Right        dimension 0 by one sample        Up / Down   dimension 1
//   PageUp / PageDown   dimension 2
//   Tab, Shift+Tab      select a dimension (marked '>')  - / =       move the selected one
//   left mouse drag     dimensions 0 (x) and 1 (y, upwards) continuously: the window's width
//                       or height spans the dimension's whole range
//   Space               auto-play along the diagonal, back and forth
//   B                   toggle blending of the samples around the point (a new Player)
//   H                   hide / show the overlay
//   Esc, Q              quit
// Keys step a full-turn dimension round the turn; everything else stops at the ends.
//
// Navigation (navigation.h) holds where the viewer is and how input moves it; this file maps
// GLFW's events onto it. The swapchain, and the formats it takes, are swapchain.h's.
//
// One frame is in flight: Player::render() waits for the GPU anyway, and its next frame writes
// the display image the previous blit read, so each frame waits for the previous submission
// before rendering.

#include "player/window.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <fmt/format.h>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/core/timing.h"
#include "engine/gpu/buffer.h"
#include "engine/image/png.h"
#include "player/navigation.h"
#include "player/overlay.h"
#include "player/swapchain.h"

namespace rayfold::player {
namespace {

constexpr const char* kHelp =
    "rayfold-play controls: Left/Right, Up/Down, PageUp/PageDown move dimensions 0, 1, 2 by a sample;\n"
    "  Tab selects a dimension, -/= move it; drag with the left button moves dimensions 0 and 1;\n"
    "  Space auto-plays along the diagonal; B toggles blending; H the overlay; Esc or Q quits.\n";

// ---------------------------------------------------------------------------------------------
// GLFW

std::string glfw_error() {
  const char* description = nullptr;
  glfwGetError(&description);
  return description ? description : "unknown GLFW error";
}

// glfwInit/glfwTerminate for the scope of one play_in_window call.
class GlfwSession {
 public:
  GlfwSession() {
    if (!glfwInit()) throw device_error("cannot open a window: {}", glfw_error());
    if (!glfwVulkanSupported()) {
      glfwTerminate();
      throw device_error("cannot open a window: GLFW finds no Vulkan loader with surface support");
    }
  }
  ~GlfwSession() { glfwTerminate(); }
  GlfwSession(const GlfwSession&) = delete;
  GlfwSession& operator=(const GlfwSession&) = delete;
};

using WindowHandle = std::unique_ptr<GLFWwindow, decltype(&glfwDestroyWindow)>;

WindowHandle open_window(uint32_t width, uint32_t height, const std::string& title) {
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);  // Vulkan draws, not OpenGL
  glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
  GLFWwindow* window =
      glfwCreateWindow(static_cast<int>(width), static_cast<int>(height), title.c_str(), nullptr, nullptr);
  if (!window) throw device_error("cannot open a window: {}", glfw_error());
  return WindowHandle(window, glfwDestroyWindow);
}

// The caller's device choice plus what presenting through GLFW needs.
gpu::ContextOptions presenting(const gpu::ContextOptions& device) {
  gpu::ContextOptions options = device;
  uint32_t count = 0;
  const char** names = glfwGetRequiredInstanceExtensions(&count);
  if (!names) throw device_error("cannot open a window: {}", glfw_error());
  options.instance_extensions.insert(options.instance_extensions.end(), names, names + count);
  options.presentation = [](vk::Instance instance, vk::PhysicalDevice physical, uint32_t family) {
    return glfwGetPhysicalDevicePresentationSupport(instance, physical, family) == GLFW_TRUE;
  };
  return options;
}

vk::Extent2D framebuffer_size(GLFWwindow* window) {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window, &w, &h);
  return {static_cast<uint32_t>(std::max(w, 0)), static_cast<uint32_t>(std::max(h, 0))};
}

// ---------------------------------------------------------------------------------------------
// Commands

// One whole-image barrier on a colour image; `from`/`to` name the stages and accesses on each side.
void image_barrier(const vk::raii::CommandBuffer& cmd, vk::Image image, vk::ImageLayout old_layout,
                   vk::ImageLayout new_layout, vk::PipelineStageFlags2 src_stage, vk::AccessFlags2 src_access,
                   vk::PipelineStageFlags2 dst_stage, vk::AccessFlags2 dst_access) {
  const vk::ImageMemoryBarrier2 barrier{.srcStageMask = src_stage,
                                        .srcAccessMask = src_access,
                                        .dstStageMask = dst_stage,
                                        .dstAccessMask = dst_access,
                                        .oldLayout = old_layout,
                                        .newLayout = new_layout,
                                        .srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED,
                                        .dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED,
                                        .image = image,
                                        .subresourceRange = {vk::ImageAspectFlagBits::eColor, 0, 1, 0, 1}};
  cmd.pipelineBarrier2(vk::DependencyInfo{.imageMemoryBarrierCount = 1, .pImageMemoryBarriers = &barrier});
}

// ---------------------------------------------------------------------------------------------
// The overlay's text.

std::string dimension_line(const Dimension& d, double index, bool selected) {
  // Dimension::value is defined at samples; between them the parameter moves linearly.
  const int below = static_cast<int>(std::floor(index));
  const int above = std::min(below + 1, d.samples - 1);
  const double value = d.value(below) + (index - below) * (d.value(above) - d.value(below));
  const char* unit = d.kind == DimensionKind::Animation ? "s" : "deg";
  return fmt::format("{} {} {:.2f}/{}  {:.1f} {}", selected ? '>' : ' ', d.name, index, d.samples - 1, value, unit);
}

// Short lines: at the content's own frame size (often 64 pixels wide) a long one is cut off.
std::vector<std::string> overlay_lines(const ParameterSpace& space, const Navigation& nav, const FrameStats& stats,
                                       double interval_ms, bool blend) {
  std::vector<std::string> lines;
  for (size_t d = 0; d < space.dimensions().size(); ++d)
    lines.push_back(dimension_line(space.dimensions()[d], nav.point()[d], d == nav.selected()));
  lines.push_back(fmt::format("{:.1f} ms/frame  render {:.1f}", interval_ms, stats.total_ms));
  lines.push_back(fmt::format("entropy {:.1f} gpu {:.1f} add {:.1f} draw {:.1f}", stats.entropy_decode_ms,
                              stats.gpu_decode_ms, stats.additions_ms, stats.draw_ms));
  lines.push_back(
      fmt::format("sample {}  decoded {} reused {}", stats.sample, stats.images_decoded, stats.images_reused));
  if (blend || nav.autoplaying())
    lines.push_back(fmt::format("{}{}", blend ? "blend " : "", nav.autoplaying() ? "playing" : ""));
  return lines;
}

// ---------------------------------------------------------------------------------------------
// The window, its swapchain and the loop.

class WindowLoop {
 public:
  WindowLoop(gpu::Context& context, GLFWwindow* window, const PlaybackContent& content, const PlayerSettings& settings,
             const WindowOptions& options, Navigation& navigation)
      : context_(context),
        window_(window),
        content_(content),
        settings_(settings),
        options_(options),
        nav_(navigation),
        surface_(make_surface()),
        overlay_(context),
        command_pool_(context.device(),
                      vk::CommandPoolCreateInfo{.flags = vk::CommandPoolCreateFlagBits::eResetCommandBuffer,
                                                .queueFamilyIndex = context.queue_family()}),
        command_buffer_(
            std::move(vk::raii::CommandBuffers(context.device(),
                                               vk::CommandBufferAllocateInfo{.commandPool = *command_pool_,
                                                                             .level = vk::CommandBufferLevel::ePrimary,
                                                                             .commandBufferCount = 1})[0])),
        acquired_(context.device(), vk::SemaphoreCreateInfo{}),
        frame_done_(context.device(), vk::FenceCreateInfo{.flags = vk::FenceCreateFlagBits::eSignaled}) {
    glfwSetWindowUserPointer(window_, this);
    glfwSetKeyCallback(window_, [](GLFWwindow* w, int key, int, int action, int mods) {
      static_cast<WindowLoop*>(glfwGetWindowUserPointer(w))->on_key(key, action, mods);
    });
    glfwSetMouseButtonCallback(window_, [](GLFWwindow* w, int button, int action, int) {
      static_cast<WindowLoop*>(glfwGetWindowUserPointer(w))->on_mouse_button(button, action);
    });
    glfwSetCursorPosCallback(window_, [](GLFWwindow* w, double x, double y) {
      static_cast<WindowLoop*>(glfwGetWindowUserPointer(w))->on_cursor(x, y);
    });
    glfwSetFramebufferSizeCallback(window_, [](GLFWwindow* w, int, int) {
      static_cast<WindowLoop*>(glfwGetWindowUserPointer(w))->stale_ = true;
    });
  }

  ~WindowLoop() {
    // Nothing below may be destroyed while the last frame's commands or its present still use it.
    try {
      context_.device().waitIdle();
    } catch (const vk::SystemError& e) {
      log::error("waiting for the device before closing the window failed: {}", e.what());
    }
    glfwSetWindowUserPointer(window_, nullptr);
    glfwSetKeyCallback(window_, nullptr);
    glfwSetMouseButtonCallback(window_, nullptr);
    glfwSetCursorPosCallback(window_, nullptr);
    glfwSetFramebufferSizeCallback(window_, nullptr);
  }
  WindowLoop(const WindowLoop&) = delete;
  WindowLoop& operator=(const WindowLoop&) = delete;

  int run() {
    fmt::print("{}", kHelp);
    std::fflush(stdout);
    Clock::time_point last_present = Clock::now();
    while (!glfwWindowShouldClose(window_)) {
      glfwPollEvents();
      if (!ready_swapchain()) {
        glfwWaitEvents();  // minimised: nothing to draw until the window comes back
        continue;
      }
      const Clock::time_point now = Clock::now();
      const double seconds = std::chrono::duration<double>(now - last_present).count();
      nav_.advance(seconds);
      if (!draw_frame(seconds)) continue;  // the swapchain went stale: make a new one and retry
      last_present = now;
      if (options_.frames > 0 && ++presented_ >= options_.frames) break;
    }
    if (!options_.capture.empty()) write_capture();
    return 0;
  }

 private:
  vk::raii::SurfaceKHR make_surface() {
    VkSurfaceKHR raw = VK_NULL_HANDLE;
    if (glfwCreateWindowSurface(*context_.instance(), window_, nullptr, &raw) != VK_SUCCESS)
      throw device_error("cannot open a window: no Vulkan surface for it ({})", glfw_error());
    vk::raii::SurfaceKHR surface(context_.instance(), raw);
    if (!context_.physical_device().getSurfaceSupportKHR(context_.queue_family(), *surface))
      throw device_error("cannot open a window: device '{}' cannot present to it", context_.info().name);
    return surface;
  }

  std::unique_ptr<Player> make_player() const {
    PlayerSettings s = settings_;
    s.blend = blend_;
    return std::make_unique<Player>(context_, content_, s);
  }

  // A swapchain matching the window, (re)made when it went stale; false while minimised.
  bool ready_swapchain() {
    if (swapchain_ && swapchain_->valid() && !stale_) return true;
    const vk::Extent2D size = framebuffer_size(window_);
    if (size.width == 0 || size.height == 0) return false;
    context_.device().waitIdle();  // the old swapchain's images may still be in use
    auto next = std::make_unique<Swapchain>(context_, surface_, size, !options_.capture.empty(), swapchain_.get());
    swapchain_ = std::move(next);
    stale_ = false;
    if (!swapchain_->valid()) return false;
    const vk::Extent2D extent = swapchain_->extent();
    // The Player draws at the swapchain's size, so the blit below copies texels one to one.
    if (!player_) player_ = make_player();
    if (player_->width() != extent.width || player_->height() != extent.height)
      player_->resize(extent.width, extent.height);
    if (!options_.capture.empty())
      capture_ = gpu::Buffer(context_, vk::DeviceSize{extent.width} * extent.height * 4,
                             vk::BufferUsageFlagBits::eTransferDst, gpu::MemoryUse::Readback);
    captured_ = false;
    return true;
  }

  // One frame; false when the swapchain turned out stale before anything was presented.
  bool draw_frame(double seconds) {
    const vk::raii::Device& device = context_.device();
    // The previous frame's blit has read the display image and waited on `acquired_`.
    if (device.waitForFences(*frame_done_, VK_TRUE, UINT64_MAX) != vk::Result::eSuccess)
      throw device_error("waiting for the previous frame failed");

    uint32_t index = 0;
    try {
      vk::Result result;
      std::tie(result, index) = swapchain_->handle().acquireNextImage(UINT64_MAX, *acquired_);
      if (result == vk::Result::eSuboptimalKHR) stale_ = true;  // still usable: present it, then remake
    } catch (const vk::OutOfDateKHRError&) {
      stale_ = true;
      return false;
    }

    if (toggle_blend_) {
      toggle_blend_ = false;
      blend_ = !blend_;
      player_.reset();  // one Player's device memory at a time
      player_ = make_player();
      player_->resize(swapchain_->extent().width, swapchain_->extent().height);
    }
    const ParameterPoint next = nav_.ahead(seconds);
    const FrameStats stats = player_->render(nav_.point(), nav_.autoplaying() ? &next : nullptr);

    device.resetFences(*frame_done_);
    command_buffer_.reset();
    command_buffer_.begin(vk::CommandBufferBeginInfo{.flags = vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
    record(index, overlay_lines(content_.space, nav_, stats, seconds * 1000.0, blend_));
    command_buffer_.end();
    submit(index);
    present(index);
    return true;
  }

  void record(uint32_t index, const std::vector<std::string>& lines) {
    const vk::raii::CommandBuffer& cmd = command_buffer_;
    const vk::Image target = swapchain_->image(index);
    const vk::Extent2D extent = swapchain_->extent();
    gpu::GpuImage& display = player_->display_image();
    using Stage = vk::PipelineStageFlagBits2;
    using Access = vk::AccessFlagBits2;

    // The display image stays in eTransferSrcOptimal; this only orders the Player's writes
    // before the blit's reads. The swapchain image's old contents are not needed.
    image_barrier(cmd, display.handle(), vk::ImageLayout::eTransferSrcOptimal, vk::ImageLayout::eTransferSrcOptimal,
                  Stage::eAllCommands, Access::eMemoryWrite, Stage::eBlit, Access::eTransferRead);
    image_barrier(cmd, target, vk::ImageLayout::eUndefined, vk::ImageLayout::eTransferDstOptimal, Stage::eBlit, {},
                  Stage::eBlit, Access::eTransferWrite);

    // Same size, nearest filtering: a copy that swaps R and B where the swapchain is BGRA.
    const vk::Offset3D src_end{static_cast<int32_t>(display.desc().width), static_cast<int32_t>(display.desc().height),
                               1};
    const vk::Offset3D dst_end{static_cast<int32_t>(extent.width), static_cast<int32_t>(extent.height), 1};
    const vk::ImageBlit blit{.srcSubresource = {vk::ImageAspectFlagBits::eColor, 0, 0, 1},
                             .srcOffsets = std::array{vk::Offset3D{0, 0, 0}, src_end},
                             .dstSubresource = {vk::ImageAspectFlagBits::eColor, 0, 0, 1},
                             .dstOffsets = std::array{vk::Offset3D{0, 0, 0}, dst_end}};
    cmd.blitImage(display.handle(), vk::ImageLayout::eTransferSrcOptimal, target, vk::ImageLayout::eTransferDstOptimal,
                  blit, vk::Filter::eNearest);

    if (!options_.capture.empty()) {
      // Read back before the overlay, so the capture is the picture alone.
      image_barrier(cmd, target, vk::ImageLayout::eTransferDstOptimal, vk::ImageLayout::eTransferSrcOptimal,
                    Stage::eBlit, Access::eTransferWrite, Stage::eCopy, Access::eTransferRead);
      cmd.copyImageToBuffer(target, vk::ImageLayout::eTransferSrcOptimal, capture_.handle(),
                            vk::BufferImageCopy{.imageSubresource = {vk::ImageAspectFlagBits::eColor, 0, 0, 1},
                                                .imageExtent = {extent.width, extent.height, 1}});
      image_barrier(cmd, target, vk::ImageLayout::eTransferSrcOptimal, vk::ImageLayout::eTransferDstOptimal,
                    Stage::eCopy, {}, Stage::eCopy, Access::eTransferWrite);
      gpu::barrier_to_host(cmd);
      captured_ = true;
    }

    if (show_overlay_) {
      image_barrier(cmd, target, vk::ImageLayout::eTransferDstOptimal, vk::ImageLayout::eTransferDstOptimal,
                    Stage::eAllTransfer, Access::eTransferWrite, Stage::eCopy, Access::eTransferWrite);
      overlay_.record(cmd, target, extent, lines, extent.width >= 1280 ? 2 : 1);
    }
    // Presentation needs no access mask: the semaphore signalled after this orders it.
    image_barrier(cmd, target, vk::ImageLayout::eTransferDstOptimal, vk::ImageLayout::ePresentSrcKHR,
                  Stage::eAllTransfer, Access::eTransferWrite, Stage::eNone, {});
  }

  void submit(uint32_t index) {
    // The blit's layout transition waits for the acquire, at the transfer stages it happens in.
    const vk::SemaphoreSubmitInfo wait{.semaphore = *acquired_, .stageMask = vk::PipelineStageFlagBits2::eAllTransfer};
    const vk::SemaphoreSubmitInfo signal{.semaphore = *swapchain_->rendered(index),
                                         .stageMask = vk::PipelineStageFlagBits2::eAllTransfer};
    const vk::CommandBufferSubmitInfo command{.commandBuffer = *command_buffer_};
    context_.queue().submit2(vk::SubmitInfo2{.waitSemaphoreInfoCount = 1,
                                             .pWaitSemaphoreInfos = &wait,
                                             .commandBufferInfoCount = 1,
                                             .pCommandBufferInfos = &command,
                                             .signalSemaphoreInfoCount = 1,
                                             .pSignalSemaphoreInfos = &signal},
                             *frame_done_);
  }

  void present(uint32_t index) {
    const vk::Semaphore rendered = *swapchain_->rendered(index);
    const vk::SwapchainKHR swapchain = *swapchain_->handle();
    try {
      const vk::Result result = context_.queue().presentKHR(vk::PresentInfoKHR{.waitSemaphoreCount = 1,
                                                                               .pWaitSemaphores = &rendered,
                                                                               .swapchainCount = 1,
                                                                               .pSwapchains = &swapchain,
                                                                               .pImageIndices = &index});
      if (result == vk::Result::eSuboptimalKHR) stale_ = true;
    } catch (const vk::OutOfDateKHRError&) {
      stale_ = true;  // the frame was drawn; the next one goes to a new swapchain
    }
  }

  void write_capture() {
    if (!captured_) {
      log::warn("no frame was presented: nothing captured to {}", options_.capture.string());
      return;
    }
    context_.device().waitIdle();
    const vk::Extent2D extent = swapchain_->extent();
    const auto bytes = capture_.download<uint8_t>(context_, size_t{extent.width} * extent.height * 4);
    const bool bgra = swapchain_->bgra();
    Image image(static_cast<int>(extent.width), static_cast<int>(extent.height));
    std::span<float> out = image.floats();
    for (size_t i = 0; i < bytes.size(); i += 4) {
      out[i + 0] = bytes[i + (bgra ? 2 : 0)] / 255.0f;
      out[i + 1] = bytes[i + 1] / 255.0f;
      out[i + 2] = bytes[i + (bgra ? 0 : 2)] / 255.0f;
      out[i + 3] = 1.0f;  // the window is opaque
    }
    // The values are already gamma-encoded: stored as they are.
    write_png(options_.capture, image, PngEncoding::Linear);
  }

  // Input --------------------------------------------------------------------------------------

  void on_key(int key, int action, int mods) {
    if (action == GLFW_RELEASE) return;
    const bool repeat = action == GLFW_REPEAT;
    switch (key) {
      case GLFW_KEY_RIGHT: nav_.step(0, +1); break;
      case GLFW_KEY_LEFT: nav_.step(0, -1); break;
      case GLFW_KEY_UP: nav_.step(1, +1); break;
      case GLFW_KEY_DOWN: nav_.step(1, -1); break;
      case GLFW_KEY_PAGE_UP: nav_.step(2, +1); break;
      case GLFW_KEY_PAGE_DOWN: nav_.step(2, -1); break;
      case GLFW_KEY_TAB: nav_.select(mods & GLFW_MOD_SHIFT ? -1 : +1); break;
      case GLFW_KEY_EQUAL:
      case GLFW_KEY_KP_ADD: nav_.step(nav_.selected(), +1); break;
      case GLFW_KEY_MINUS:
      case GLFW_KEY_KP_SUBTRACT: nav_.step(nav_.selected(), -1); break;
      case GLFW_KEY_SPACE:
        if (!repeat) nav_.toggle_autoplay();
        break;
      case GLFW_KEY_B:
        if (!repeat) toggle_blend_ = true;  // applied between frames, when no GPU work is pending
        break;
      case GLFW_KEY_H:
        if (!repeat) show_overlay_ = !show_overlay_;
        break;
      case GLFW_KEY_ESCAPE:
      case GLFW_KEY_Q: glfwSetWindowShouldClose(window_, GLFW_TRUE); break;
      default: break;
    }
  }

  void on_mouse_button(int button, int action) {
    if (button != GLFW_MOUSE_BUTTON_LEFT) return;
    dragging_ = action == GLFW_PRESS;
    if (dragging_) glfwGetCursorPos(window_, &cursor_x_, &cursor_y_);
  }

  void on_cursor(double x, double y) {
    if (dragging_) {
      int w = 0, h = 0;
      glfwGetWindowSize(window_, &w, &h);  // cursor positions are in window, not framebuffer, units
      if (w > 0 && h > 0) nav_.drag((x - cursor_x_) / w, (y - cursor_y_) / h);
    }
    cursor_x_ = x;
    cursor_y_ = y;
  }

  gpu::Context& context_;
  GLFWwindow* window_;
  const PlaybackContent& content_;
  const PlayerSettings settings_;
  const WindowOptions& options_;
  Navigation& nav_;

  // Declared in destruction order's reverse: the surface outlives its swapchain.
  vk::raii::SurfaceKHR surface_;
  std::unique_ptr<Swapchain> swapchain_;
  std::unique_ptr<Player> player_;
  TextOverlay overlay_;
  vk::raii::CommandPool command_pool_;
  vk::raii::CommandBuffer command_buffer_;
  vk::raii::Semaphore acquired_;
  vk::raii::Fence frame_done_;
  gpu::Buffer capture_;

  bool stale_ = true;  // the swapchain must be (re)made before the next frame
  bool captured_ = false;
  bool blend_ = settings_.blend;
  bool toggle_blend_ = false;
  bool show_overlay_ = true;
  bool dragging_ = false;
  double cursor_x_ = 0, cursor_y_ = 0;
  size_t presented_ = 0;
};

// The window's first size: asked for, else the Player's display size, else the content's frames.
vk::Extent2D initial_size(const PlaybackContent& content, const PlayerSettings& settings,
                          const WindowOptions& options) {
  if (options.width > 0 && options.height > 0) return {options.width, options.height};
  if (settings.width > 0 && settings.height > 0) return {settings.width, settings.height};
  return {static_cast<uint32_t>(content.space.image().width), static_cast<uint32_t>(content.space.image().height)};
}

}  // namespace

int play_in_window(const PlaybackContent& content, const gpu::ContextOptions& device, const PlayerSettings& settings,
                   const WindowOptions& options) {
  Navigation navigation(content.space.dimensions(), options.start);  // a bad --start fails before a window opens
  const vk::Extent2D size = initial_size(content, settings, options);

  GlfwSession glfw;
  const WindowHandle window =
      open_window(size.width, size.height,
                  fmt::format("rayfold-play \u2014 {}", content.pack.path().filename().string()));
  std::shared_ptr<gpu::ValidationLog> validation;
  int code = 0;
  {
    gpu::Context context(presenting(device));
    validation = context.validation_log();
    WindowLoop loop(context, window.get(), content, settings, options, navigation);
    code = loop.run();
  }
  // After the context is gone, so that messages about objects left at device destruction count.
  if (validation) validation->require_empty();
  return code;
}

}  // namespace rayfold::player
