#pragma once
// Playing a reflector back through its layered environment maps (docs/design.md, "Environment
// maps"; object_reflector.vert/.frag): the uniforms, the pipeline, Schlick's table and the
// bindings the reference raster (ObjectRaster::render_reflector) and the player draw with alike.

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include <glm/mat3x2.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>

#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"
#include "engine/gpu/gpu_image.h"
#include "engine/gpu/pipeline.h"
#include "engine/scene/impostor.h"
#include "engine/scene/scene.h"

namespace rayfold::gpu {

// The std140 block of shaders/include/reflector.glsl.
struct ReflectorUniforms {
  glm::mat4 world_from_object;
  glm::vec4 normal_row0, normal_row1, normal_row2;
  glm::vec4 eye;  // w: the MIP bias
  glm::vec4 local_impostor, local_half_extent, local_origin;
  glm::vec4 distant_impostor, distant_half_extent, distant_origin;
  glm::vec4 f0, f90;
};
static_assert(sizeof(ReflectorUniforms) == 256);
static_assert(offsetof(ReflectorUniforms, eye) == 112);
static_assert(offsetof(ReflectorUniforms, local_impostor) == 128);
static_assert(offsetof(ReflectorUniforms, local_origin) == 160);
static_assert(offsetof(ReflectorUniforms, distant_impostor) == 176);
static_assert(offsetof(ReflectorUniforms, distant_origin) == 208);
static_assert(offsetof(ReflectorUniforms, f0) == 224);
static_assert(offsetof(ReflectorUniforms, f90) == 240);

// A reflector's maps at one frame: the distant map always, the local one where it has one.
struct ReflectorPlacement {
  glm::mat4 world_from_object{1.0f};
  glm::vec3 eye{0.0f};
  std::optional<Impostor> local;  // none: no local map
  Impostor distant;
  bool split_hull = false;  // hull triangles read the distant map alone
  SchlickTerms schlick;
  float lod_bias = 0.0f;
};
ReflectorUniforms reflector_uniforms(const ReflectorPlacement& placement);

// The shader code of an impostor's shape (impostor.glsl).
uint32_t impostor_code(ImpostorShape shape);

// object_reflector.vert/.frag over the depth pre-pass, into the object raster's colour target.
GraphicsPipelineDesc reflector_pipeline();

// Schlick's (1 − cos θ)⁵ at kSchlickTableSize cosines, as an R32F image the reflector's
// fragment shader reads linearly.
GpuImage schlick_table(Context& context);

// Per triangle of a mesh, 1 where it lies on the mesh's convex hull (convex_hull_triangles), as
// the shader reads them; at least one word, so a reflector without the split binds something.
Buffer hull_flags(Context& context, std::span<const uint8_t> on_hull);

// What one reflector draw binds.
struct ReflectorBindings {
  const GpuImage* diffuse = nullptr;
  vk::Sampler diffuse_sampler;
  const Buffer* uniforms = nullptr;  // a ReflectorUniforms
  const GpuImage* local = nullptr;   // any cube map when the uniforms say there is no local map
  const GpuImage* distant = nullptr;
  vk::Sampler cube_sampler;
  const GpuImage* schlick = nullptr;
  vk::Sampler schlick_sampler;
  const Buffer* hull = nullptr;
};
DescriptorWrites reflector_writes(const ReflectorBindings& b);

}  // namespace rayfold::gpu
