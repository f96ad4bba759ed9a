#include "player/texture_builder.h"

#include <cstddef>

#include "engine/core/error.h"
#include "engine/gpu/chart_mip_chain.h"
#include "player/level_add.h"
#include "shaders/constants.h"  // generated from shaders/include/*.glsl

namespace rayfold::player {
namespace {

// The push constants of the compose and decimate passes, mirroring texture_compose.glsl and
// mip_decimate.glsl; the asserts state the offsets GLSL gives them (push constants are laid out
// by std430 rules). The add pass's are level_add.h's.

// Level images per layer the compose pass reads directly.
constexpr uint32_t kComposeLevels = glsl::texture_compose::kLevels;

struct ComposeParams {
  uint32_t width, height, used_width, used_height;
  float gamma, weight;
  uint32_t diffuse_levels, specular_levels, accumulate;
};
static_assert(sizeof(ComposeParams) == 36);
static_assert(offsetof(ComposeParams, width) == 0);
static_assert(offsetof(ComposeParams, height) == 4);
static_assert(offsetof(ComposeParams, used_width) == 8);
static_assert(offsetof(ComposeParams, used_height) == 12);
static_assert(offsetof(ComposeParams, gamma) == 16);
static_assert(offsetof(ComposeParams, weight) == 20);
static_assert(offsetof(ComposeParams, diffuse_levels) == 24);
static_assert(offsetof(ComposeParams, specular_levels) == 28);
static_assert(offsetof(ComposeParams, accumulate) == 32);

struct DecimateParams {
  uint32_t fine_offset, fine_width, fine_used_w, fine_used_h;
  uint32_t coarse_offset, coarse_width, coarse_height, used_w, used_h;
};
static_assert(sizeof(DecimateParams) == 36);
static_assert(offsetof(DecimateParams, fine_offset) == 0);
static_assert(offsetof(DecimateParams, fine_width) == 4);
static_assert(offsetof(DecimateParams, fine_used_w) == 8);
static_assert(offsetof(DecimateParams, fine_used_h) == 12);
static_assert(offsetof(DecimateParams, coarse_offset) == 16);
static_assert(offsetof(DecimateParams, coarse_width) == 20);
static_assert(offsetof(DecimateParams, coarse_height) == 24);
static_assert(offsetof(DecimateParams, used_w) == 28);
static_assert(offsetof(DecimateParams, used_h) == 32);

constexpr vk::BufferUsageFlags kStorage = vk::BufferUsageFlagBits::eStorageBuffer | gpu::kTransferBoth;

uint32_t groups(uint32_t n, uint32_t size) { return (n + size - 1) / size; }

}  // namespace

TextureBuilder::TextureBuilder(gpu::Context& context, gpu::FilterMode filter, float gamma)
    : context_(context),
      filter_(filter),
      gamma_(gamma),
      add_(context, "level_add.comp", {vk::DescriptorType::eStorageBuffer, vk::DescriptorType::eStorageBuffer},
           sizeof(LevelAddParams)),
      compose_(context, "texture_compose.comp",
               std::vector<vk::DescriptorType>(2 * kComposeLevels + 1, vk::DescriptorType::eStorageBuffer),
               sizeof(ComposeParams)),
      decimate_(context, "mip_decimate.comp", {vk::DescriptorType::eStorageBuffer}, sizeof(DecimateParams)),
      zero_(context, 16, kStorage, gpu::MemoryUse::DeviceLocal) {}

uint32_t TextureBuilder::levels_for(const codec::BlockChart& chart) const {
  const bool one_level = filter_ == gpu::FilterMode::Bilinear || filter_ == gpu::FilterMode::Nearest;
  return one_level ? 1u : gpu::full_mip_count(chart.width, chart.height);
}

void TextureBuilder::record(const vk::raii::CommandBuffer& cmd, const codec::BlockChart& chart,
                            std::span<const TextureSource> sources, ObjectTexture& t) {
  const uint32_t w = chart.width, h = chart.height, levels = levels_for(chart);
  if (t.width != w || t.height != h || t.levels != levels) {
    t = ObjectTexture{w, h, levels, {}, {}, {}};
    const size_t rgb = size_t{w} * h * 3 * sizeof(float);
    for (auto& sum : t.sums) sum = gpu::Buffer(context_, rgb, kStorage, gpu::MemoryUse::DeviceLocal);
    size_t texels = 0;
    for (uint32_t l = 0; l < levels; ++l) texels += size_t{gpu::mip_size(w, l)} * gpu::mip_size(h, l);
    t.chain = gpu::Buffer(context_, texels * 16, kStorage, gpu::MemoryUse::DeviceLocal);
    t.image = gpu::GpuImage(context_, gpu::ImageDesc{.format = vk::Format::eR32G32B32A32Sfloat,
                                                     .width = w,
                                                     .height = h,
                                                     .mip_levels = levels,
                                                     .usage = vk::ImageUsageFlagBits::eSampled |
                                                              vk::ImageUsageFlagBits::eTransferDst});
  }
  const uint32_t count = w * h * 3;
  for (size_t k = 0; k < sources.size(); ++k) {
    // Each layer's levels go to the compose pass directly, up to kComposeLevels of them; a deeper
    // pyramid's finest levels are first summed into the layer's scratch buffer.
    std::array<std::vector<const gpu::Buffer*>, codec::kTextureLayerCount> inputs;
    for (int layer = 0; layer < codec::kTextureLayerCount; ++layer) {
      const auto& levels_of_layer = sources[k].layers[size_t(layer)];
      for (const gpu::Buffer* level : levels_of_layer)
        if (level->size() != count * sizeof(float)) throw internal_error("level image of the wrong size");
      auto& in = inputs[size_t(layer)];
      if (levels_of_layer.size() <= kComposeLevels) {
        in = levels_of_layer;
        continue;
      }
      in.assign(levels_of_layer.begin(), levels_of_layer.begin() + (kComposeLevels - 1));
      for (size_t l = kComposeLevels - 1; l < levels_of_layer.size(); ++l) {
        add_.bind(
            cmd,
            gpu::DescriptorWrites().storage_buffer(0, *levels_of_layer[l]).storage_buffer(1, t.sums[size_t(layer)]));
        add_.push_constants(cmd, LevelAddParams{count, l == kComposeLevels - 1 ? 1u : 0u});
        cmd.dispatch(groups(count, glsl::level_add::kGroupSize), 1, 1);
        gpu::barrier_compute_to_compute(cmd);
      }
      in.push_back(&t.sums[size_t(layer)]);
    }
    gpu::DescriptorWrites writes;
    for (int layer = 0; layer < codec::kTextureLayerCount; ++layer)
      for (uint32_t slot = 0; slot < kComposeLevels; ++slot) {
        const auto& in = inputs[size_t(layer)];
        writes.storage_buffer(uint32_t(layer) * kComposeLevels + slot, slot < in.size() ? *in[slot] : zero_);
      }
    writes.storage_buffer(2 * kComposeLevels, t.chain);
    compose_.bind(cmd, writes);
    compose_.push_constants(cmd,
                            ComposeParams{w, h, chart.used_width, chart.used_height, gamma_, sources[k].weight,
                                          uint32_t(inputs[0].size()), uint32_t(inputs[1].size()), k == 0 ? 0u : 1u});
    cmd.dispatch(groups(w, glsl::texture_compose::kGroupSize), groups(h, glsl::texture_compose::kGroupSize), 1);
    gpu::barrier_compute_to_compute(cmd);
  }
  // The MIP chain by used-region decimation, level by level.
  uint32_t offset = 0;
  std::vector<uint32_t> level_offset{0};
  for (uint32_t l = 1; l < levels; ++l) {
    const uint32_t fine_w = gpu::mip_size(w, l - 1), fine_h = gpu::mip_size(h, l - 1);
    const uint32_t cw = gpu::mip_size(w, l), ch = gpu::mip_size(h, l);
    const uint32_t coarse_offset = offset + fine_w * fine_h;
    decimate_.bind(cmd, gpu::DescriptorWrites().storage_buffer(0, t.chain));
    decimate_.push_constants(cmd, DecimateParams{offset, fine_w, gpu::used_mip_size(chart.used_width, l - 1),
                                                 gpu::used_mip_size(chart.used_height, l - 1), coarse_offset, cw, ch,
                                                 gpu::used_mip_size(chart.used_width, l),
                                                 gpu::used_mip_size(chart.used_height, l)});
    cmd.dispatch(groups(cw, glsl::mip_decimate::kGroupSize), groups(ch, glsl::mip_decimate::kGroupSize), 1);
    gpu::barrier_compute_to_compute(cmd);
    offset = coarse_offset;
    level_offset.push_back(offset);
  }
  // Into the sampled image.
  gpu::barrier_all(cmd);
  t.image.transition(cmd, vk::ImageLayout::eTransferDstOptimal);
  std::vector<vk::BufferImageCopy> copies;
  for (uint32_t l = 0; l < levels; ++l)
    copies.push_back(vk::BufferImageCopy{.bufferOffset = vk::DeviceSize(level_offset[l]) * 16,
                                         .imageSubresource = {vk::ImageAspectFlagBits::eColor, l, 0, 1},
                                         .imageExtent = {gpu::mip_size(w, l), gpu::mip_size(h, l), 1}});
  cmd.copyBufferToImage(t.chain.handle(), t.image.handle(), vk::ImageLayout::eTransferDstOptimal, copies);
  t.image.transition(cmd, vk::ImageLayout::eShaderReadOnlyOptimal);
}

}  // namespace rayfold::player
