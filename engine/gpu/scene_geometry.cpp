#include "engine/gpu/scene_geometry.h"

#include <cstddef>

#include "engine/core/error.h"

namespace rayfold::gpu {

SceneGeometry::SceneGeometry(Context& context, const Scene& scene) {
  for (const Object& object : scene.objects) {
    const Mesh& mesh = object.mesh;
    if (mesh.positions.empty() || mesh.indices.empty())
      throw bad_input("object has no triangles").for_object(object.name);
    std::vector<SceneVertex> vertices(mesh.positions.size());
    for (size_t i = 0; i < vertices.size(); ++i)
      vertices[i] = {mesh.positions[i], i < mesh.normals.size() ? mesh.normals[i] : glm::vec3(0, 1, 0),
                     i < mesh.uvs.size() ? mesh.uvs[i] : glm::vec2(0)};
    ObjectBuffers b{.vertices = Buffer(context, vertices.size() * sizeof(SceneVertex),
                                       vk::BufferUsageFlagBits::eVertexBuffer, MemoryUse::DeviceLocal),
                    .indices = Buffer(context, mesh.indices.size() * sizeof(uint32_t),
                                      vk::BufferUsageFlagBits::eIndexBuffer, MemoryUse::DeviceLocal),
                    .index_count = static_cast<uint32_t>(mesh.indices.size())};
    b.vertices.upload(context, std::span<const SceneVertex>(vertices));
    b.indices.upload(context, std::span<const uint32_t>(mesh.indices));
    objects_.push_back(std::move(b));
  }
}

void SceneGeometry::draw(const vk::raii::CommandBuffer& cmd, size_t object) const {
  const ObjectBuffers& b = objects_.at(object);
  cmd.bindVertexBuffers(0, b.vertices.handle(), vk::DeviceSize{0});
  cmd.bindIndexBuffer(b.indices.handle(), 0, vk::IndexType::eUint32);
  cmd.drawIndexed(b.index_count, 1, 0, 0, 0);
}

std::vector<vk::VertexInputAttributeDescription> SceneGeometry::vertex_attributes() {
  return {
      {.location = 0, .binding = 0, .format = vk::Format::eR32G32B32Sfloat, .offset = offsetof(SceneVertex, position)},
      {.location = 1, .binding = 0, .format = vk::Format::eR32G32B32Sfloat, .offset = offsetof(SceneVertex, normal)},
      {.location = 2, .binding = 0, .format = vk::Format::eR32G32Sfloat, .offset = offsetof(SceneVertex, uv)}};
}

}  // namespace rayfold::gpu
