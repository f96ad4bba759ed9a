#pragma once
// Drawing an object through its chart (docs/design.md, "Rendering matrix and capture" and "The
// player"): object_chart.vert maps the mesh's uvs by the chart's affine transform, a fragment
// shader writes into an RGBA32F target over D32 depth, writing depth with LESS for the whole
// scene's pre-pass, else testing LESS_OR_EQUAL against it, so only the visible surface is drawn.
// Capture (its probe passes), the reference raster and playback all draw this way, so a played
// frame equals the reference raster and both equal what capture measured.

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <glm/mat3x2.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>

#include "engine/gpu/buffer.h"
#include "engine/gpu/chart_mapping.h"
#include "engine/gpu/context.h"
#include "engine/gpu/gpu_image.h"
#include "engine/gpu/pipeline.h"
#include "engine/gpu/reflector_shading.h"
#include "engine/gpu/render_target.h"
#include "engine/gpu/scene_geometry.h"
#include "engine/image/image.h"
#include "engine/scene/impostor.h"
#include "engine/scene/scene.h"

namespace rayfold::gpu {

// The colour target every object raster pass draws into.
constexpr vk::Format kObjectRasterFormat = vk::Format::eR32G32B32A32Sfloat;

// object_chart.vert's push constants, the layout of shaders/include/object_raster.glsl.
struct ObjectPushConstants {
  glm::mat4 clip_from_object;
  glm::vec4 uv_row0;  // u' = dot(uv_row0.xyz, (u, v, 1))
  glm::vec4 uv_row1;
};
// Push-constant (std430) offsets of the GLSL block: a field-order drift fails the build.
static_assert(sizeof(ObjectPushConstants) == 96);
static_assert(offsetof(ObjectPushConstants, clip_from_object) == 0);
static_assert(offsetof(ObjectPushConstants, uv_row0) == 64);
static_assert(offsetof(ObjectPushConstants, uv_row1) == 80);
// The rows of `uv_to_texture` as the shader reads them; identity for passes that sample nothing.
ObjectPushConstants object_push_constants(const glm::mat4& clip_from_object,
                                          const glm::mat3x2& uv_to_texture = glm::mat3x2(1, 0, 0, 1, 0, 0));

// Environment-mapped passes' uniforms (object_envmap.vert/.frag), the std140 layout of
// shaders/include/object_envmap.glsl: the object's placement, the eye, the impostor and the map's
// origin, and a MIP bias for glossy reflectors.
struct EnvironmentTexgen {
  glm::mat4 world_from_object;
  glm::vec4 normal_row0, normal_row1, normal_row2;  // rows of the normal matrix (inverse transpose)
  glm::vec4 eye;
  glm::vec4 impostor;     // xyz centre, w the shape (kImpostorBox, kImpostorEllipsoid)
  glm::vec4 half_extent;  // xyz, w the MIP bias
  glm::vec4 origin;
};
static_assert(sizeof(EnvironmentTexgen) == 176);
static_assert(offsetof(EnvironmentTexgen, normal_row0) == 64);
static_assert(offsetof(EnvironmentTexgen, eye) == 112);
static_assert(offsetof(EnvironmentTexgen, impostor) == 128);
static_assert(offsetof(EnvironmentTexgen, half_extent) == 144);
static_assert(offsetof(EnvironmentTexgen, origin) == 160);
EnvironmentTexgen environment_texgen(const glm::mat4& world_from_object, const glm::vec3& eye, const Impostor& impostor,
                                     float lod_bias = 0.0f);

// `fragment` is depth_only.frag for the pre-pass (depth_write) or a shader sampling the texture at
// binding 0, e.g. object_textured.frag.
GraphicsPipelineDesc object_raster_pipeline(const std::string& fragment, bool depth_write,
                                            std::vector<vk::DescriptorType> bindings);

// The mesh with the chart's branch cut applied to its uvs: what capture and playback upload, so
// that the affine uv_to_texture then suffices in the shader.
Mesh with_branch_cut(const Mesh& mesh, const ChartMapping& mapping);

// An RGBA32F texture of `levels` MIP levels from `texels`: level 0 first, each level row-major at
// its mip_size.
GpuImage upload_texture(Context& context, uint32_t width, uint32_t height, uint32_t levels,
                        std::span<const glm::vec4> texels);
// An RGBA32F cube map of faces size × size and `levels` levels: each level's six faces in
// Vulkan's order (+X, −X, +Y, −Y, +Z, −Z), each row-major, level 0 first (TexelLayout::cube_chain).
GpuImage upload_cube_map(Context& context, uint32_t size, uint32_t levels, std::span<const glm::vec4> texels);

// A scene's objects on the device with the depth pre-pass and the textured pipeline.
class ObjectRaster {
 public:
  ObjectRaster(Context& context, const Scene& scene);

  // Depth of every object of `scene` (posed) into `target`, every attachment cleared first.
  void render_depth(const Scene& scene, const glm::mat4& clip_from_world, RenderTarget& target);
  // Records one rendering of `object` with `texture` through `uv_to_texture` over the depth
  // pre-pass, the colour cleared to 0 first; `area` limits the pass to a rectangle.
  void record_textured(const vk::raii::CommandBuffer& cmd, const Scene& scene, const glm::mat4& clip_from_world,
                       size_t object, const glm::mat3x2& uv_to_texture, const GpuImage& texture,
                       const vk::raii::Sampler& sampler, RenderTarget& target,
                       std::optional<vk::Rect2D> area = std::nullopt);
  // The depth pre-pass, then `object` textured, read back: the sampler's output where the object
  // is the visible surface, 0 elsewhere.
  Image render_textured(const Scene& scene, const glm::mat4& clip_from_world, size_t object,
                        const glm::mat3x2& uv_to_texture, const GpuImage& texture, const vk::raii::Sampler& sampler,
                        uint32_t width, uint32_t height);
  // Records one rendering of `object` through cube map `environment` as `texgen` (a uniform
  // buffer holding an EnvironmentTexgen) looks it up, over the depth pre-pass, colour cleared first.
  void record_environment_mapped(const vk::raii::CommandBuffer& cmd, const Scene& scene,
                                 const glm::mat4& clip_from_world, size_t object, const Buffer& texgen,
                                 const GpuImage& environment, const vk::raii::Sampler& sampler, RenderTarget& target,
                                 std::optional<vk::Rect2D> area = std::nullopt);
  // The depth pre-pass, then `object` as a reflector played back (reflector_shading.h) through
  // `uv_to_texture` for its diffuse texture, read back as render_textured's.
  Image render_reflector(const Scene& scene, const glm::mat4& clip_from_world, size_t object,
                         const glm::mat3x2& uv_to_texture, const ReflectorBindings& bindings, uint32_t width,
                         uint32_t height);

 private:
  Context& context_;
  SceneGeometry geometry_;
  GraphicsPipeline depth_pipeline_;
  GraphicsPipeline textured_pipeline_;
  // Built on first use: a pipeline costs lavapipe's JIT tens of milliseconds, and most rasters
  // draw no reflector.
  std::optional<GraphicsPipeline> environment_pipeline_;
  std::optional<GraphicsPipeline> reflector_pipeline_;
};

}  // namespace rayfold::gpu
