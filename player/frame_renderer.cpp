#include "player/frame_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "engine/core/error.h"
#include "engine/gpu/object_raster.h"
#include "engine/gpu/reflector_shading.h"
#include "engine/gpu/sampler.h"
#include "engine/image/pixel_filter.h"
#include "shaders/constants.h"  // generated from shaders/include/*.glsl

namespace rayfold::player {
namespace {

// Mirrors shaders/include/display_filter.glsl; the asserts state the offsets GLSL gives it.
struct DisplayFilterParams {
  uint32_t width, height;
  int32_t supersampling, first, size;
  float inverse_gamma;
};
static_assert(sizeof(DisplayFilterParams) == 24);
static_assert(offsetof(DisplayFilterParams, width) == 0);
static_assert(offsetof(DisplayFilterParams, height) == 4);
static_assert(offsetof(DisplayFilterParams, supersampling) == 8);
static_assert(offsetof(DisplayFilterParams, first) == 12);
static_assert(offsetof(DisplayFilterParams, size) == 16);
static_assert(offsetof(DisplayFilterParams, inverse_gamma) == 20);

}  // namespace

FrameRenderer::FrameRenderer(gpu::Context& context, gpu::FilterMode filter, int supersampling, float gamma)
    : context_(context),
      filter_(filter),
      supersampling_(std::max(1, supersampling)),
      gamma_(gamma),
      depth_pipeline_(context, gpu::object_raster_pipeline("depth_only.frag", true, {})),
      color_pipeline_(context, gpu::object_raster_pipeline("object_textured.frag", false,
                                                           {vk::DescriptorType::eCombinedImageSampler})),
      display_filter_(context, "display_filter.comp",
                      {vk::DescriptorType::eStorageImage, vk::DescriptorType::eStorageImage,
                       vk::DescriptorType::eStorageBuffer, vk::DescriptorType::eStorageBuffer},
                      sizeof(DisplayFilterParams)) {
  for (int v = 0; v < 2; ++v)
    for (int u = 0; u < 2; ++u)
      samplers_.push_back(gpu::make_sampler(context, filter, u ? gpu::AddressMode::Repeat : gpu::AddressMode::Clamp,
                                            v ? gpu::AddressMode::Repeat : gpu::AddressMode::Clamp));
  // The pixel filter's taps around a display pixel, as filter_image_to_display weighs
  // them: the same for every pixel, so computed once.
  const PixelFilter pixel_filter;
  const int s = supersampling_;
  const int reach = static_cast<int>(std::ceil(pixel_filter.radius() * s));
  footprint_first_ = s / 2 - reach;
  footprint_size_ = 2 * reach + 1;
  std::vector<float> w(size_t(footprint_size_) * footprint_size_);
  for (int j = 0; j < footprint_size_; ++j)
    for (int i = 0; i < footprint_size_; ++i) {
      const float dx = (footprint_first_ + i + 0.5f) / s - 0.5f, dy = (footprint_first_ + j + 0.5f) / s - 0.5f;
      w[size_t(j) * footprint_size_ + i] = pixel_filter.weight({dx, dy});
    }
  weights_ = gpu::Buffer(context, w.size() * sizeof(float),
                         vk::BufferUsageFlagBits::eStorageBuffer | gpu::kTransferBoth, gpu::MemoryUse::DeviceLocal);
  weights_.upload(context, std::span<const float>(w));
}

void FrameRenderer::resize(uint32_t width, uint32_t height) {
  if (width == width_ && height == height_) return;
  // Sizes the device cannot hold are refused before anything is made.
  const gpu::DeviceInfo& device = context_.info();
  const uint64_t ss = uint64_t(supersampling_);
  if (width * ss > device.max_image_dimension_2d || height * ss > device.max_image_dimension_2d)
    throw bad_input("a {}x{} display at {}x supersampling needs {}x{} images; {} allows {} per side", width, height, ss,
                    width * ss, height * ss, device.name, device.max_image_dimension_2d);
  if (uint64_t{width} * height * 16 > device.max_storage_range)
    throw bad_input("a {}x{} display needs a {} MiB frame buffer; {} binds at most {} MiB", width, height,
                    (uint64_t{width} * height * 16) >> 20, device.name, device.max_storage_range >> 20);
  width_ = width;
  height_ = height;
  const uint32_t s = uint32_t(supersampling_);
  target_.emplace(context_, width * s, height * s, std::vector<vk::Format>{vk::Format::eR32G32B32A32Sfloat}, true);
  display_ = gpu::GpuImage(context_,
                           gpu::ImageDesc{.format = vk::Format::eR8G8B8A8Unorm,
                                          .width = width,
                                          .height = height,
                                          .usage = vk::ImageUsageFlagBits::eStorage | vk::ImageUsageFlagBits::eSampled |
                                                   vk::ImageUsageFlagBits::eTransferSrc});
  linear_ = gpu::Buffer(context_, size_t{width} * height * 16,
                        vk::BufferUsageFlagBits::eStorageBuffer | gpu::kTransferBoth, gpu::MemoryUse::DeviceLocal);
}

void FrameRenderer::record(const vk::raii::CommandBuffer& cmd, const glm::mat4& clip_from_world,
                           const std::vector<DrawItem>& items) {
  gpu::RenderTarget& target = *target_;
  // Depth of the whole scene first, so each object colours only the pixels where it is visible.
  target.begin(cmd);
  depth_pipeline_.bind(cmd, gpu::DescriptorWrites(), target.width(), target.height());
  for (const DrawItem& item : items) {
    depth_pipeline_.push_constants(cmd, gpu::object_push_constants(clip_from_world * item.object_to_world));
    item.geometry->draw(cmd, 0);
  }
  target.end(cmd);

  const bool any_reflector =
      std::any_of(items.begin(), items.end(), [](const DrawItem& i) { return i.reflector.has_value(); });
  if (any_reflector && !reflectors_)
    reflectors_.emplace(Reflectors{gpu::GraphicsPipeline(context_, gpu::reflector_pipeline()),
                                   gpu::schlick_table(context_),
                                   gpu::make_sampler(context_, gpu::FilterMode::Trilinear),
                                   gpu::make_sampler(context_, gpu::FilterMode::Bilinear)});
  target.begin_over_depth(cmd);
  for (const DrawItem& item : items) {
    if (!item.texture) continue;
    const gpu::ChartMapping& mapping = item.chart->mapping;
    const vk::raii::Sampler& sampler = samplers_[size_t(mapping.wraps_u) + 2 * size_t(mapping.wraps_v)];
    if (item.reflector) {
      const ReflectorDraw& r = *item.reflector;
      reflectors_->pipeline.bind(cmd,
                                 gpu::reflector_writes({.diffuse = item.texture,
                                                        .diffuse_sampler = *sampler,
                                                        .uniforms = r.uniforms,
                                                        .local = r.local ? r.local : r.distant,
                                                        .distant = r.distant,
                                                        .cube_sampler = *reflectors_->cube_sampler,
                                                        .schlick = &reflectors_->schlick,
                                                        .schlick_sampler = *reflectors_->table_sampler,
                                                        .hull = r.hull}),
                                 target.width(), target.height());
      reflectors_->pipeline.push_constants(cmd, gpu::object_push_constants(clip_from_world * item.object_to_world,
                                                                           mapping.uv_to_texture));
      item.geometry->draw(cmd, 0);
      continue;
    }
    color_pipeline_.bind(cmd, gpu::DescriptorWrites().sampled_image(0, *item.texture, *sampler), target.width(),
                         target.height());
    color_pipeline_.push_constants(cmd, gpu::object_push_constants(clip_from_world * item.object_to_world,
                                                                   mapping.uv_to_texture));
    item.geometry->draw(cmd, 0);
  }
  target.end(cmd);

  target.color(0).transition(cmd, vk::ImageLayout::eGeneral);
  display_.transition(cmd, vk::ImageLayout::eGeneral);
  display_filter_.bind(cmd, gpu::DescriptorWrites()
                                .storage_image(0, target.color(0))
                                .storage_image(1, display_)
                                .storage_buffer(2, weights_)
                                .storage_buffer(3, linear_));
  display_filter_.push_constants(cmd, DisplayFilterParams{width_, height_, supersampling_, footprint_first_,
                                                          footprint_size_, 1.0f / gamma_});
  constexpr uint32_t group = glsl::display_filter::kGroupSize;
  cmd.dispatch((width_ + group - 1) / group, (height_ + group - 1) / group, 1);
  display_.transition(cmd, vk::ImageLayout::eTransferSrcOptimal);
}

}  // namespace rayfold::player
