#include "engine/gpu/scene_raster.h"

#include <algorithm>
#include <array>
#include <cstddef>

#include <glm/gtc/type_ptr.hpp>

#include "engine/core/error.h"
#include "engine/gpu/render_target.h"
#include "engine/gpu/sampler.h"
#include "engine/image/color.h"
#include "shaders/constants.h"  // generated from shaders/include/*.glsl

namespace rayfold::gpu {
namespace {

constexpr int kMaxLights = glsl::scene_preview::kMaxLights;

// Mirrors of the structs in shaders/include/scene_preview.glsl; the asserts state the offsets
// GLSL gives them (std140 for the uniform buffers, std430 for the push constants).
struct FrameUniforms {
  glm::vec4 camera_position;
  glm::vec4 light_position[kMaxLights];
  glm::vec4 light_radiance[kMaxLights];
  glm::ivec4 light_count;
  glm::vec4 ambient;
};
static_assert(sizeof(FrameUniforms) == 304);
static_assert(offsetof(FrameUniforms, camera_position) == 0);
static_assert(offsetof(FrameUniforms, light_position) == 16);
static_assert(offsetof(FrameUniforms, light_radiance) == 144);
static_assert(offsetof(FrameUniforms, light_count) == 272);
static_assert(offsetof(FrameUniforms, ambient) == 288);

struct MaterialUniforms {
  glm::vec4 base_color;
  glm::vec4 emissive;
  glm::ivec4 has_texture;
};
static_assert(sizeof(MaterialUniforms) == 48);
static_assert(offsetof(MaterialUniforms, base_color) == 0);
static_assert(offsetof(MaterialUniforms, emissive) == 16);
static_assert(offsetof(MaterialUniforms, has_texture) == 32);

struct PreviewObject {
  glm::mat4 clip_from_object;
  glm::mat4 world_from_object;
};
static_assert(sizeof(PreviewObject) == 128);
static_assert(offsetof(PreviewObject, clip_from_object) == 0);
static_assert(offsetof(PreviewObject, world_from_object) == 64);

GpuImage upload_texture(Context& context, const Image& image) {
  GpuImage texture(context, ImageDesc{.format = vk::Format::eR32G32B32A32Sfloat,
                                      .width = static_cast<uint32_t>(image.width()),
                                      .height = static_cast<uint32_t>(image.height())});
  texture.upload_level(context, 0, 0, image);
  return texture;
}

}  // namespace

SceneRaster::SceneRaster(Context& context, const Scene& scene) : context_(context), geometry_(context, scene) {
  for (const Texture& t : scene.textures)
    textures_.push_back(upload_texture(context, t.srgb ? srgb_to_linear(t.image) : t.image));
  white_ = upload_texture(context, Image(1, 1, glm::vec4(1.0f)));
  sampler_ = make_sampler(context, FilterMode::Bilinear, AddressMode::Repeat);
}

Image SceneRaster::render_preview(const Scene& scene, const Camera& camera, uint32_t width, uint32_t height) {
  if (scene.objects.size() != geometry_.object_count()) throw internal_error("SceneRaster used with a different scene");
  const vk::Format format = vk::Format::eR32G32B32A32Sfloat;
  RenderTarget target(context_, width, height, {format}, true);
  const GraphicsPipeline pipeline(context_,
                                  GraphicsPipelineDesc{.vertex_shader = "scene_preview.vert",
                                                       .fragment_shader = "scene_preview.frag",
                                                       .color_formats = {format},
                                                       .depth_format = vk::Format::eD32Sfloat,
                                                       .vertex_stride = SceneGeometry::vertex_stride(),
                                                       .attributes = SceneGeometry::vertex_attributes(),
                                                       .bindings = {vk::DescriptorType::eUniformBuffer,
                                                                    vk::DescriptorType::eUniformBuffer,
                                                                    vk::DescriptorType::eCombinedImageSampler},
                                                       .push_constant_bytes = sizeof(PreviewObject)});

  const glm::mat4 view = scene.view_matrix(camera);
  const glm::mat4 projection = scene.projection_matrix(camera, static_cast<float>(width) / static_cast<float>(height));

  FrameUniforms frame{};
  frame.camera_position = glm::vec4(glm::vec3(glm::inverse(view)[3]), 1.0f);
  int count = 0;
  for (const Light& light : scene.lights) {
    if (count == kMaxLights) break;
    const bool directional = light.type == LightType::Directional;
    frame.light_position[count] =
        directional ? glm::vec4(-scene.light_direction(light), 0.0f) : glm::vec4(scene.light_position(light), 1.0f);
    frame.light_radiance[count] = glm::vec4(light.color * light.intensity, 0.0f);
    ++count;
  }
  frame.light_count = glm::ivec4(count, 0, 0, 0);
  frame.ambient = glm::vec4(glm::vec3(count ? 0.3f : 3.0f), 0.0f);  // unlit scenes still show their shapes
  Buffer frame_buffer(context_, sizeof frame, vk::BufferUsageFlagBits::eUniformBuffer, MemoryUse::Upload);
  frame_buffer.upload(context_, std::as_bytes(std::span(&frame, 1)));

  std::vector<Buffer> material_buffers;
  for (const Object& object : scene.objects) {
    const Material& m = scene.material_of(object);
    const MaterialUniforms u{.base_color = m.base_color,
                             .emissive = glm::vec4(m.emissive, 0.0f),
                             .has_texture = glm::ivec4(m.base_color_texture >= 0 ? 1 : 0, 0, 0, 0)};
    material_buffers.emplace_back(context_, sizeof u, vk::BufferUsageFlagBits::eUniformBuffer, MemoryUse::Upload);
    material_buffers.back().upload(context_, std::as_bytes(std::span(&u, 1)));
  }

  context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    target.begin(cmd);
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      const Object& object = scene.objects[i];
      const Material& m = scene.material_of(object);
      const GpuImage& texture =
          m.base_color_texture >= 0 ? textures_.at(static_cast<size_t>(m.base_color_texture)) : white_;
      pipeline.bind(cmd,
                    DescriptorWrites()
                        .uniform_buffer(0, frame_buffer)
                        .uniform_buffer(1, material_buffers[i])
                        .sampled_image(2, texture, *sampler_),
                    width, height);
      const glm::mat4 world = scene.object_to_world(object);
      pipeline.push_constants(cmd, PreviewObject{projection * view * world, world});
      geometry_.draw(cmd, i);
    }
    target.end(cmd);
  });
  return target.read_rgba(context_, 0);
}

std::vector<uint32_t> SceneRaster::render_object_ids(const Scene& scene, const Camera& camera, uint32_t width,
                                                     uint32_t height) {
  if (scene.objects.size() != geometry_.object_count()) throw internal_error("SceneRaster used with a different scene");
  const vk::Format format = vk::Format::eR32Uint;
  RenderTarget target(context_, width, height, {format}, true);
  const GraphicsPipeline pipeline(context_, GraphicsPipelineDesc{.vertex_shader = "scene_preview.vert",
                                                                 .fragment_shader = "object_id.frag",
                                                                 .color_formats = {format},
                                                                 .depth_format = vk::Format::eD32Sfloat,
                                                                 .vertex_stride = SceneGeometry::vertex_stride(),
                                                                 .attributes = SceneGeometry::vertex_attributes(),
                                                                 .bindings = {vk::DescriptorType::eUniformBuffer},
                                                                 .push_constant_bytes = sizeof(PreviewObject)});

  // One small uniform buffer per object holds its id (object_id.frag says why not a push constant).
  std::vector<Buffer> id_buffers;
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const glm::uvec4 id(static_cast<uint32_t>(i + 1), 0u, 0u, 0u);
    id_buffers.emplace_back(context_, sizeof id, vk::BufferUsageFlagBits::eUniformBuffer, MemoryUse::Upload);
    id_buffers.back().upload(context_, std::as_bytes(std::span(&id, 1)));
  }

  const glm::mat4 view = scene.view_matrix(camera);
  const glm::mat4 projection = scene.projection_matrix(camera, static_cast<float>(width) / static_cast<float>(height));
  context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    target.begin(cmd);
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      pipeline.bind(cmd, DescriptorWrites().uniform_buffer(0, id_buffers[i]), width, height);
      const glm::mat4 world = scene.object_to_world(scene.objects[i]);
      pipeline.push_constants(cmd, PreviewObject{projection * view * world, world});
      geometry_.draw(cmd, i);
    }
    target.end(cmd);
  });
  return target.read_uint(context_, 0);
}

}  // namespace rayfold::gpu
