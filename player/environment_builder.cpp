#include "player/environment_builder.h"

#include <cstddef>

#include "engine/codec/cube_atlas.h"
#include "engine/core/error.h"
#include "player/level_add.h"
#include "shaders/constants.h"  // generated from shaders/include/*.glsl

namespace rayfold::player {
namespace {

// Mirrors shaders/include/cube_compose.glsl; the asserts state the offsets GLSL gives it.
struct ComposeParams {
  uint32_t face_size, level, coverage, chain_offset;
  float gamma, weight;
  uint32_t accumulate;
};
static_assert(sizeof(ComposeParams) == 28);
static_assert(offsetof(ComposeParams, chain_offset) == 12);
static_assert(offsetof(ComposeParams, gamma) == 16);
static_assert(offsetof(ComposeParams, weight) == 20);
static_assert(offsetof(ComposeParams, accumulate) == 24);

constexpr vk::BufferUsageFlags kStorage = vk::BufferUsageFlagBits::eStorageBuffer | gpu::kTransferBoth;

uint32_t groups(uint32_t n, uint32_t size) { return (n + size - 1) / size; }

}  // namespace

EnvironmentBuilder::EnvironmentBuilder(gpu::Context& context, float gamma)
    : context_(context),
      gamma_(gamma),
      add_(context, "level_add.comp", {vk::DescriptorType::eStorageBuffer, vk::DescriptorType::eStorageBuffer},
           sizeof(LevelAddParams)),
      compose_(context, "cube_compose.comp", {vk::DescriptorType::eStorageBuffer, vk::DescriptorType::eStorageBuffer},
               sizeof(ComposeParams)) {}

void EnvironmentBuilder::record(const vk::raii::CommandBuffer& cmd, const codec::ObjectBlock& block,
                                std::span<const MapSource> sources, CubeTexture& map) {
  const uint32_t s = block.environment.face_size, levels = codec::cube_level_count(s);
  const bool coverage = codec::environment_layer(block) == codec::Layer::EnvironmentLocal;
  const uint32_t w = block.chart.width, h = block.chart.height;
  if (map.face_size != s || map.coverage != coverage) {
    map = CubeTexture{s, coverage, {}, {}, {}};
    map.atlas = gpu::Buffer(context_, size_t{w} * h * 3 * sizeof(float), kStorage, gpu::MemoryUse::DeviceLocal);
    size_t texels = 0;
    for (uint32_t l = 0; l < levels; ++l) texels += 6 * size_t{s >> l} * (s >> l);
    map.chain = gpu::Buffer(context_, texels * 16, kStorage, gpu::MemoryUse::DeviceLocal);
    map.image = gpu::GpuImage(context_, gpu::ImageDesc{.format = vk::Format::eR32G32B32A32Sfloat,
                                                       .width = s,
                                                       .height = s,
                                                       .mip_levels = levels,
                                                       .cube = true,
                                                       .usage = vk::ImageUsageFlagBits::eSampled |
                                                                vk::ImageUsageFlagBits::eTransferDst});
  }
  const uint32_t count = w * h * 3;
  for (size_t k = 0; k < sources.size(); ++k) {
    if (sources[k].levels.empty()) throw internal_error("an environment map's sample without levels");
    for (size_t l = 0; l < sources[k].levels.size(); ++l) {
      const gpu::Buffer& level = *sources[k].levels[l];
      if (level.size() != count * sizeof(float)) throw internal_error("map level image of the wrong size");
      add_.bind(cmd, gpu::DescriptorWrites().storage_buffer(0, level).storage_buffer(1, map.atlas));
      add_.push_constants(cmd, LevelAddParams{count, l == 0 ? 1u : 0u});
      cmd.dispatch(groups(count, glsl::level_add::kGroupSize), 1, 1);
      gpu::barrier_compute_to_compute(cmd);
    }
    uint32_t offset = 0;
    for (uint32_t l = 0; l < levels; ++l) {
      const uint32_t n = s >> l;
      compose_.bind(cmd, gpu::DescriptorWrites().storage_buffer(0, map.atlas).storage_buffer(1, map.chain));
      compose_.push_constants(cmd, ComposeParams{s, l, coverage ? 1u : 0u, offset, gamma_, sources[k].weight,
                                                 k == 0 ? 0u : 1u});
      cmd.dispatch(groups(n, glsl::cube_compose::kGroupSize), groups(6 * n, glsl::cube_compose::kGroupSize), 1);
      gpu::barrier_compute_to_compute(cmd);
      offset += 6 * n * n;
    }
  }
  gpu::barrier_all(cmd);
  map.image.transition(cmd, vk::ImageLayout::eTransferDstOptimal);
  std::vector<vk::BufferImageCopy> copies;
  vk::DeviceSize offset = 0;
  for (uint32_t l = 0; l < levels; ++l) {
    const uint32_t n = s >> l;
    copies.push_back(vk::BufferImageCopy{.bufferOffset = offset,
                                         .imageSubresource = {vk::ImageAspectFlagBits::eColor, l, 0, 6},
                                         .imageExtent = {n, n, 1}});
    offset += vk::DeviceSize(6) * n * n * 16;
  }
  cmd.copyBufferToImage(map.chain.handle(), map.image.handle(), vk::ImageLayout::eTransferDstOptimal, copies);
  map.image.transition(cmd, vk::ImageLayout::eShaderReadOnlyOptimal);
}

}  // namespace rayfold::player
