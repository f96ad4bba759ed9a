#include "engine/gpu/render_target.h"

#include <cstring>

#include "engine/core/error.h"

namespace rayfold::gpu {
namespace {

bool is_integer(vk::Format f) { return f == vk::Format::eR32Uint || f == vk::Format::eR32G32B32A32Uint; }

}  // namespace

RenderTarget::RenderTarget(Context& context, uint32_t width, uint32_t height, std::vector<vk::Format> color_formats,
                           bool depth)
    : width_(width), height_(height), color_formats_(std::move(color_formats)) {
  for (vk::Format f : color_formats_)
    colors_.emplace_back(context,
                         ImageDesc{.format = f,
                                   .width = width,
                                   .height = height,
                                   .usage = vk::ImageUsageFlagBits::eColorAttachment |
                                            vk::ImageUsageFlagBits::eSampled | vk::ImageUsageFlagBits::eStorage});
  if (depth)
    depth_.emplace(context, ImageDesc{.format = vk::Format::eD32Sfloat,
                                      .width = width,
                                      .height = height,
                                      .usage = vk::ImageUsageFlagBits::eDepthStencilAttachment |
                                               vk::ImageUsageFlagBits::eSampled});
}

void RenderTarget::begin(const vk::raii::CommandBuffer& cmd, std::array<float, 4> clear) {
  begin_rendering(cmd, true, true, clear);
}

void RenderTarget::resume(const vk::raii::CommandBuffer& cmd) { begin_rendering(cmd, false, false, {}); }

void RenderTarget::begin_over_depth(const vk::raii::CommandBuffer& cmd, std::array<float, 4> clear,
                                    std::optional<vk::Rect2D> area) {
  begin_rendering(cmd, true, false, clear, area);
}

void RenderTarget::begin_rendering(const vk::raii::CommandBuffer& cmd, bool clear_colors, bool clear_depth,
                                   std::array<float, 4> clear_color, std::optional<vk::Rect2D> area) {
  std::vector<vk::RenderingAttachmentInfo> attachments;
  for (size_t i = 0; i < colors_.size(); ++i) {
    colors_[i].transition(cmd, vk::ImageLayout::eColorAttachmentOptimal);
    vk::ClearValue value;
    if (is_integer(color_formats_[i])) value.color = vk::ClearColorValue(std::array<uint32_t, 4>{0, 0, 0, 0});
    else value.color = vk::ClearColorValue(clear_color);
    attachments.push_back({.imageView = colors_[i].attachment_view(),
                           .imageLayout = vk::ImageLayout::eColorAttachmentOptimal,
                           .loadOp = clear_colors ? vk::AttachmentLoadOp::eClear : vk::AttachmentLoadOp::eLoad,
                           .storeOp = vk::AttachmentStoreOp::eStore,
                           .clearValue = value});
  }
  vk::RenderingAttachmentInfo depth_attachment;
  if (depth_) {
    depth_->transition(cmd, vk::ImageLayout::eDepthAttachmentOptimal);
    depth_attachment = {.imageView = depth_->attachment_view(),
                        .imageLayout = vk::ImageLayout::eDepthAttachmentOptimal,
                        .loadOp = clear_depth ? vk::AttachmentLoadOp::eClear : vk::AttachmentLoadOp::eLoad,
                        .storeOp = vk::AttachmentStoreOp::eStore,
                        .clearValue = vk::ClearValue(vk::ClearDepthStencilValue{1.0f, 0})};
  }
  cmd.beginRendering(vk::RenderingInfo{.renderArea = area.value_or(vk::Rect2D{{0, 0}, {width_, height_}}),
                                       .layerCount = 1,
                                       .colorAttachmentCount = static_cast<uint32_t>(attachments.size()),
                                       .pColorAttachments = attachments.data(),
                                       .pDepthAttachment = depth_ ? &depth_attachment : nullptr});
}

void RenderTarget::end(const vk::raii::CommandBuffer& cmd) {
  cmd.endRendering();
  for (auto& c : colors_) c.transition(cmd, vk::ImageLayout::eShaderReadOnlyOptimal);
  if (depth_) depth_->transition(cmd, vk::ImageLayout::eShaderReadOnlyOptimal);
}

Image RenderTarget::read_rgba(Context& context, size_t index) { return colors_.at(index).download_rgba(context); }

std::vector<uint32_t> RenderTarget::read_uint(Context& context, size_t index) {
  if (color_formats_.at(index) != vk::Format::eR32Uint) throw internal_error("read_uint needs an R32_UINT attachment");
  const auto bytes = colors_[index].download_level(context, 0, 0);
  std::vector<uint32_t> values(bytes.size() / 4);
  std::memcpy(values.data(), bytes.data(), bytes.size());
  return values;
}

GpuImage& RenderTarget::depth() {
  if (!depth_) throw internal_error("render target has no depth attachment");
  return *depth_;
}

std::vector<float> RenderTarget::read_depth(Context& context) {
  if (!depth_) throw internal_error("render target has no depth attachment");
  const auto bytes = depth_->download_level(context, 0, 0);
  std::vector<float> values(bytes.size() / 4);
  std::memcpy(values.data(), bytes.data(), bytes.size());
  return values;
}

}  // namespace rayfold::gpu
