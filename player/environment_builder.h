#pragma once
// A reflector's environment map at a parameter sample, built on the GPU from its decoded level
// images (docs/design.md, "Environment maps"): the pyramid's levels added into the cube atlas
// (cube_atlas.h), then level by level each MIP level decoded from its residual and the level above
// it and raised to linear into the cube chain (cube_compose.comp), copied into a cube image.

#include <cstdint>
#include <span>
#include <vector>

#include "engine/codec/content.h"
#include "engine/gpu/buffer.h"
#include "engine/gpu/gpu_image.h"
#include "engine/gpu/pipeline.h"

namespace rayfold::player {

// The decoded level images of one sample's map, top level first, and the sample's weight.
struct MapSource {
  std::vector<const gpu::Buffer*> levels;
  float weight = 1.0f;
};

// The device resources of one map, reused from frame to frame while its size stays.
struct CubeTexture {
  uint32_t face_size = 0;
  bool coverage = false;
  gpu::Buffer atlas;  // RGB floats of the atlas, decoded in place
  gpu::Buffer chain;  // RGBA floats, every level's six faces, level 0 first
  gpu::GpuImage image;
};

class EnvironmentBuilder {
 public:
  EnvironmentBuilder(gpu::Context& context, float gamma);

  // Records `map` (re)made for the environment map's block as Σ_k weight_k · linear(sources[k]).
  void record(const vk::raii::CommandBuffer& cmd, const codec::ObjectBlock& block, std::span<const MapSource> sources,
              CubeTexture& map);

 private:
  gpu::Context& context_;
  float gamma_;
  gpu::ComputePipeline add_;
  gpu::ComputePipeline compose_;
};

}  // namespace rayfold::player
