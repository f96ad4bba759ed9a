#include "engine/gpu/reflector_shading.h"

#include <cmath>

#include <glm/matrix.hpp>

#include "engine/core/error.h"
#include "engine/gpu/object_raster.h"
#include "engine/gpu/scene_geometry.h"
#include "shaders/constants.h"  // generated from shaders/include/*.glsl

namespace rayfold::gpu {

uint32_t impostor_code(ImpostorShape shape) {
  return shape == ImpostorShape::Box ? glsl::impostor::kImpostorBox : glsl::impostor::kImpostorEllipsoid;
}

ReflectorUniforms reflector_uniforms(const ReflectorPlacement& p) {
  // glm is column-major: the normal matrix's rows are its transpose's columns.
  const glm::mat3 rows = glm::inverse(glm::mat3(p.world_from_object));
  const Impostor& local = p.local ? *p.local : p.distant;
  const auto impostor = [](const Impostor& i) { return glm::vec4(i.center, float(impostor_code(i.shape))); };
  return {p.world_from_object,
          glm::vec4(rows[0], 0.0f),
          glm::vec4(rows[1], 0.0f),
          glm::vec4(rows[2], 0.0f),
          glm::vec4(p.eye, p.lod_bias),
          impostor(local),
          glm::vec4(local.half_extent, p.local ? 1.0f : 0.0f),
          glm::vec4(local.origin, p.split_hull ? 1.0f : 0.0f),
          impostor(p.distant),
          glm::vec4(p.distant.half_extent, 0.0f),
          glm::vec4(p.distant.origin, 0.0f),
          glm::vec4(p.schlick.f0, 0.0f),
          glm::vec4(p.schlick.f90, 0.0f)};
}

GraphicsPipelineDesc reflector_pipeline() {
  return GraphicsPipelineDesc{
      .vertex_shader = "object_reflector.vert",
      .fragment_shader = "object_reflector.frag",
      .color_formats = {kObjectRasterFormat},
      .depth_format = vk::Format::eD32Sfloat,
      .vertex_stride = SceneGeometry::vertex_stride(),
      .attributes = SceneGeometry::vertex_attributes(),
      .bindings = {vk::DescriptorType::eCombinedImageSampler, vk::DescriptorType::eUniformBuffer,
                   vk::DescriptorType::eCombinedImageSampler, vk::DescriptorType::eCombinedImageSampler,
                   vk::DescriptorType::eCombinedImageSampler, vk::DescriptorType::eStorageBuffer},
      .push_constant_bytes = sizeof(ObjectPushConstants),
      .cull = vk::CullModeFlagBits::eNone,
      .depth_test = true,
      .depth_write = false,
      .depth_compare = vk::CompareOp::eLessOrEqual};
}

GpuImage schlick_table(Context& context) {
  constexpr uint32_t n = glsl::reflector::kSchlickTableSize;
  std::vector<float> values(n);
  for (uint32_t i = 0; i < n; ++i) values[i] = float(std::pow(1.0 - double(i) / double(n - 1), 5.0));
  GpuImage image(context, ImageDesc{.format = vk::Format::eR32Sfloat,
                                    .width = n,
                                    .height = 1,
                                    .usage = vk::ImageUsageFlagBits::eSampled | vk::ImageUsageFlagBits::eTransferDst});
  Buffer staging(context, values.size() * sizeof(float), vk::BufferUsageFlagBits::eTransferSrc, MemoryUse::Upload);
  staging.upload(context, std::span<const float>(values));
  context.submit_and_wait(
      [&](const vk::raii::CommandBuffer& cmd) { image.record_upload_levels(cmd, staging.handle()); });
  return image;
}

Buffer hull_flags(Context& context, std::span<const uint8_t> on_hull) {
  std::vector<uint32_t> words(std::max<size_t>(on_hull.size(), 1), 0u);
  for (size_t t = 0; t < on_hull.size(); ++t) words[t] = on_hull[t] ? 1u : 0u;
  Buffer buffer(context, words.size() * sizeof(uint32_t),
                vk::BufferUsageFlagBits::eStorageBuffer | vk::BufferUsageFlagBits::eTransferDst,
                MemoryUse::DeviceLocal);
  buffer.upload(context, std::span<const uint32_t>(words));
  return buffer;
}

DescriptorWrites reflector_writes(const ReflectorBindings& b) {
  if (!b.diffuse || !b.uniforms || !b.local || !b.distant || !b.schlick || !b.hull)
    throw internal_error("a reflector draw with a binding missing");
  if (!b.local->desc().cube || !b.distant->desc().cube) throw internal_error("a reflector's maps must be cube maps");
  DescriptorWrites writes;
  writes.sampled_image(0, *b.diffuse, b.diffuse_sampler)
      .uniform_buffer(1, *b.uniforms)
      .sampled_image(2, *b.local, b.cube_sampler)
      .sampled_image(3, *b.distant, b.cube_sampler)
      .sampled_image(4, *b.schlick, b.schlick_sampler)
      .storage_buffer(5, *b.hull);
  return writes;
}

}  // namespace rayfold::gpu
