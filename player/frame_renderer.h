#pragma once
// Draws a frame of compiled content (docs/design.md, "The player"): at the space's supersampling, a
// depth pre-pass of the whole scene, then every textured object through its block's chart
// (affine texture transform, addressing) with the filter mode the textures were inferred for,
// each pixel keeping the sampler's output of the visible object; then the shared pixel filter
// down to display pixels and the final gamma. The same shaders and passes as the engine's
// reference raster (codec::ContentRaster), so a played frame equals it.

#include <cstdint>
#include <optional>
#include <vector>

#include "engine/codec/content.h"
#include "engine/gpu/buffer.h"
#include "engine/gpu/gpu_image.h"
#include "engine/gpu/pipeline.h"
#include "engine/gpu/render_target.h"
#include "engine/gpu/scene_geometry.h"
#include "engine/scene/scene.h"

namespace rayfold::player {

// A reflector's maps this frame (reflector_shading.h): its uniforms, the maps and its hull flags.
struct ReflectorDraw {
  const gpu::Buffer* uniforms = nullptr;
  const gpu::GpuImage* local = nullptr;  // none: the uniforms say so
  const gpu::GpuImage* distant = nullptr;
  const gpu::Buffer* hull = nullptr;
};

// One object of the frame: its geometry (with the branch cut of its block's chart; object 0 of
// that SceneGeometry), and its texture, or none (then it only occludes); a reflector played
// through its maps has its diffuse texture and the maps.
struct DrawItem {
  const gpu::SceneGeometry* geometry = nullptr;
  glm::mat4 object_to_world{1.0f};
  const codec::BlockChart* chart = nullptr;
  const gpu::GpuImage* texture = nullptr;
  std::optional<ReflectorDraw> reflector;
};

class FrameRenderer {
 public:
  FrameRenderer(gpu::Context& context, gpu::FilterMode filter, int supersampling, float gamma);

  void resize(uint32_t width, uint32_t height);
  uint32_t width() const { return width_; }
  uint32_t height() const { return height_; }

  // Records the frame: `clip_from_world` of the camera at this size's aspect ratio.
  void record(const vk::raii::CommandBuffer& cmd, const glm::mat4& clip_from_world, const std::vector<DrawItem>& items);

  gpu::GpuImage& display() { return display_; }          // RGBA8, gamma-encoded
  const gpu::Buffer& linear() const { return linear_; }  // RGBA32F display pixels, row-major

 private:
  gpu::Context& context_;
  gpu::FilterMode filter_;
  int supersampling_;
  float gamma_;
  gpu::GraphicsPipeline depth_pipeline_;
  gpu::GraphicsPipeline color_pipeline_;
  // Made when the first reflector is drawn: its pipeline, Schlick's table and their samplers.
  struct Reflectors {
    gpu::GraphicsPipeline pipeline;
    gpu::GpuImage schlick;
    vk::raii::Sampler cube_sampler, table_sampler;
  };
  std::optional<Reflectors> reflectors_;
  gpu::ComputePipeline display_filter_;
  std::vector<vk::raii::Sampler> samplers_;  // by (wraps_u, wraps_v)
  gpu::Buffer weights_;
  int footprint_first_ = 0, footprint_size_ = 0;
  uint32_t width_ = 0, height_ = 0;
  std::optional<gpu::RenderTarget> target_;
  gpu::GpuImage display_;
  gpu::Buffer linear_;
};

}  // namespace rayfold::player
