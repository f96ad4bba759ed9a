#include "engine/gpu/object_raster.h"

#include <glm/matrix.hpp>

#include "engine/core/error.h"
#include "engine/gpu/buffer.h"
#include "shaders/constants.h"  // generated from shaders/include/*.glsl

namespace rayfold::gpu {

ObjectPushConstants object_push_constants(const glm::mat4& clip_from_object, const glm::mat3x2& m) {
  return {clip_from_object, glm::vec4(m[0][0], m[1][0], m[2][0], 0), glm::vec4(m[0][1], m[1][1], m[2][1], 0)};
}

EnvironmentTexgen environment_texgen(const glm::mat4& world_from_object, const glm::vec3& eye, const Impostor& impostor,
                                     float lod_bias) {
  const glm::mat3 normal = glm::transpose(glm::inverse(glm::mat3(world_from_object)));
  const uint32_t shape =
      impostor.shape == ImpostorShape::Box ? glsl::impostor::kImpostorBox : glsl::impostor::kImpostorEllipsoid;
  // glm is column-major: the normal matrix's rows are its transpose's columns.
  const glm::mat3 rows = glm::transpose(normal);
  return {world_from_object,
          glm::vec4(rows[0], 0.0f),
          glm::vec4(rows[1], 0.0f),
          glm::vec4(rows[2], 0.0f),
          glm::vec4(eye, 1.0f),
          glm::vec4(impostor.center, float(shape)),
          glm::vec4(impostor.half_extent, lod_bias),
          glm::vec4(impostor.origin, 1.0f)};
}

namespace {

GraphicsPipelineDesc object_pipeline(const std::string& vertex, const std::string& fragment, bool depth_write,
                                     std::vector<vk::DescriptorType> bindings) {
  return GraphicsPipelineDesc{.vertex_shader = vertex,
                              .fragment_shader = fragment,
                              .color_formats = {kObjectRasterFormat},
                              .depth_format = vk::Format::eD32Sfloat,
                              .vertex_stride = SceneGeometry::vertex_stride(),
                              .attributes = SceneGeometry::vertex_attributes(),
                              .bindings = std::move(bindings),
                              .push_constant_bytes = sizeof(ObjectPushConstants),
                              .cull = vk::CullModeFlagBits::eNone,
                              .depth_test = true,
                              .depth_write = depth_write,
                              .depth_compare = depth_write ? vk::CompareOp::eLess : vk::CompareOp::eLessOrEqual};
}

}  // namespace

GraphicsPipelineDesc object_raster_pipeline(const std::string& fragment, bool depth_write,
                                            std::vector<vk::DescriptorType> bindings) {
  return object_pipeline("object_chart.vert", fragment, depth_write, std::move(bindings));
}

Mesh with_branch_cut(const Mesh& mesh, const ChartMapping& mapping) {
  Mesh cut = mesh;
  for (glm::vec2& uv : cut.uvs) uv = mapping.cut_uv(uv);
  return cut;
}

GpuImage upload_texture(Context& context, uint32_t width, uint32_t height, uint32_t levels,
                        std::span<const glm::vec4> texels) {
  GpuImage image(context,
                 ImageDesc{.format = kObjectRasterFormat, .width = width, .height = height, .mip_levels = levels});
  if (texels.size_bytes() != image.level_chain_bytes())
    throw internal_error("{} texels for a {}x{} texture of {} levels", texels.size(), width, height, levels);
  Buffer staging(context, texels.size_bytes(), vk::BufferUsageFlagBits::eTransferSrc, MemoryUse::Upload);
  staging.upload(context, std::as_bytes(texels));
  context.submit_and_wait(
      [&](const vk::raii::CommandBuffer& cmd) { image.record_upload_levels(cmd, staging.handle()); });
  return image;
}

GpuImage upload_cube_map(Context& context, uint32_t size, uint32_t levels, std::span<const glm::vec4> texels) {
  GpuImage image(context, ImageDesc{.format = kObjectRasterFormat,
                                    .width = size,
                                    .height = size,
                                    .mip_levels = levels,
                                    .cube = true,
                                    .usage = vk::ImageUsageFlagBits::eSampled | vk::ImageUsageFlagBits::eTransferDst});
  if (texels.size_bytes() != image.level_chain_bytes())
    throw internal_error("{} texels for a {}² cube map of {} levels", texels.size(), size, levels);
  Buffer staging(context, texels.size_bytes(), vk::BufferUsageFlagBits::eTransferSrc, MemoryUse::Upload);
  staging.upload(context, std::as_bytes(texels));
  context.submit_and_wait(
      [&](const vk::raii::CommandBuffer& cmd) { image.record_upload_levels(cmd, staging.handle()); });
  return image;
}

ObjectRaster::ObjectRaster(Context& context, const Scene& scene)
    : context_(context),
      geometry_(context, scene),
      depth_pipeline_(context, object_raster_pipeline("depth_only.frag", true, {})),
      textured_pipeline_(context, object_raster_pipeline("object_textured.frag", false,
                                                         {vk::DescriptorType::eCombinedImageSampler})) {}

void ObjectRaster::render_depth(const Scene& scene, const glm::mat4& clip_from_world, RenderTarget& target) {
  context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    target.begin(cmd);
    depth_pipeline_.bind(cmd, DescriptorWrites(), target.width(), target.height());
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      depth_pipeline_.push_constants(cmd,
                                     object_push_constants(clip_from_world * scene.object_to_world(scene.objects[i])));
      geometry_.draw(cmd, i);
    }
    target.end(cmd);
  });
}

void ObjectRaster::record_textured(const vk::raii::CommandBuffer& cmd, const Scene& scene,
                                   const glm::mat4& clip_from_world, size_t object, const glm::mat3x2& uv_to_texture,
                                   const GpuImage& texture, const vk::raii::Sampler& sampler, RenderTarget& target,
                                   std::optional<vk::Rect2D> area) {
  const ObjectPushConstants push =
      object_push_constants(clip_from_world * scene.object_to_world(scene.objects[object]), uv_to_texture);
  target.begin_over_depth(cmd, {0, 0, 0, 0}, area);
  textured_pipeline_.bind(cmd, DescriptorWrites().sampled_image(0, texture, *sampler), target.width(), target.height());
  if (area) cmd.setScissor(0, *area);
  textured_pipeline_.push_constants(cmd, push);
  geometry_.draw(cmd, object);
  target.end(cmd);
}

void ObjectRaster::record_environment_mapped(const vk::raii::CommandBuffer& cmd, const Scene& scene,
                                             const glm::mat4& clip_from_world, size_t object, const Buffer& texgen,
                                             const GpuImage& environment, const vk::raii::Sampler& sampler,
                                             RenderTarget& target, std::optional<vk::Rect2D> area) {
  if (!environment.desc().cube) throw internal_error("environment-mapped rendering needs a cube map");
  if (!environment_pipeline_)
    environment_pipeline_.emplace(context_, object_pipeline("object_envmap.vert", "object_envmap.frag", false,
                                                            {vk::DescriptorType::eCombinedImageSampler,
                                                             vk::DescriptorType::eUniformBuffer}));
  target.begin_over_depth(cmd, {0, 0, 0, 0}, area);
  environment_pipeline_->bind(cmd, DescriptorWrites().sampled_image(0, environment, *sampler).uniform_buffer(1, texgen),
                              target.width(), target.height());
  if (area) cmd.setScissor(0, *area);
  environment_pipeline_->push_constants(cmd, object_push_constants(clip_from_world *
                                                                   scene.object_to_world(scene.objects[object])));
  geometry_.draw(cmd, object);
  target.end(cmd);
}

Image ObjectRaster::render_textured(const Scene& scene, const glm::mat4& clip_from_world, size_t object,
                                    const glm::mat3x2& uv_to_texture, const GpuImage& texture,
                                    const vk::raii::Sampler& sampler, uint32_t width, uint32_t height) {
  RenderTarget target(context_, width, height, {kObjectRasterFormat}, true);
  render_depth(scene, clip_from_world, target);
  context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    record_textured(cmd, scene, clip_from_world, object, uv_to_texture, texture, sampler, target);
  });
  return target.read_rgba(context_, 0);
}

Image ObjectRaster::render_reflector(const Scene& scene, const glm::mat4& clip_from_world, size_t object,
                                     const glm::mat3x2& uv_to_texture, const ReflectorBindings& bindings,
                                     uint32_t width, uint32_t height) {
  if (!reflector_pipeline_) reflector_pipeline_.emplace(context_, reflector_pipeline());
  RenderTarget target(context_, width, height, {kObjectRasterFormat}, true);
  render_depth(scene, clip_from_world, target);
  context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    target.begin_over_depth(cmd, {0, 0, 0, 0});
    reflector_pipeline_->bind(cmd, reflector_writes(bindings), target.width(), target.height());
    reflector_pipeline_->push_constants(
        cmd, object_push_constants(clip_from_world * scene.object_to_world(scene.objects[object]), uv_to_texture));
    geometry_.draw(cmd, object);
    target.end(cmd);
  });
  return target.read_rgba(context_, 0);
}

}  // namespace rayfold::gpu
