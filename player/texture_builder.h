#pragma once
// An object's texture at a parameter sample, built on the GPU from its decoded level images
// (docs/design.md, "The player"): in one compute pass, per lighting layer the pyramid levels added
// up, each layer raised from the coded gamma domain to linear and the layers summed, texels past
// the chart's used region replicated; then the MIP chain rebuilt by used-region decimation (only
// level 0 for filters that read no other) and copied into a sampled image.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/codec/content.h"
#include "engine/gpu/buffer.h"
#include "engine/gpu/gpu_image.h"
#include "engine/gpu/pipeline.h"

namespace rayfold::player {

// The decoded level images of one sample, per layer, top level first; a layer without levels
// contributes nothing. `weight` scales the sample's linear texture (1 without --blend).
struct TextureSource {
  std::array<std::vector<const gpu::Buffer*>, codec::kTextureLayerCount> layers;
  float weight = 1.0f;
};

// The device resources of one object's texture, reused from frame to frame while its size stays.
struct ObjectTexture {
  uint32_t width = 0, height = 0, levels = 0;
  std::array<gpu::Buffer, codec::kTextureLayerCount>
      sums;                                          // per layer, RGB floats: a deep pyramid's finest levels summed
  gpu::Buffer chain;                                 // every level, RGBA floats, level 0 first
  gpu::GpuImage image;
};

class TextureBuilder {
 public:
  TextureBuilder(gpu::Context& context, gpu::FilterMode filter, float gamma);

  // MIP levels the filter reads for a chart of this size (the capture's TexelLayout).
  uint32_t levels_for(const codec::BlockChart& chart) const;
  // Records `texture` (re)made for `chart` as Σ_k weight_k · linear(sources[k]).
  void record(const vk::raii::CommandBuffer& cmd, const codec::BlockChart& chart,
              std::span<const TextureSource> sources, ObjectTexture& texture);

 private:
  gpu::Context& context_;
  gpu::FilterMode filter_;
  float gamma_;
  gpu::ComputePipeline add_;
  gpu::ComputePipeline compose_;
  gpu::ComputePipeline decimate_;
  gpu::Buffer zero_;  // bound for absent layers
};

}  // namespace rayfold::player
