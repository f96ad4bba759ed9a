#pragma once
// A scene's meshes on the device: per object an interleaved vertex buffer (object-space
// position, normal, uv) and a 32-bit index buffer, uploaded once and drawn for any pose.

#include <cstdint>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "engine/gpu/buffer.h"
#include "engine/gpu/pipeline.h"
#include "engine/scene/scene.h"

namespace rayfold::gpu {

struct SceneVertex {
  glm::vec3 position;
  glm::vec3 normal;
  glm::vec2 uv;
};

class SceneGeometry {
 public:
  SceneGeometry(Context& context, const Scene& scene);

  size_t object_count() const { return objects_.size(); }
  // Binds object i's buffers and draws all its triangles.
  void draw(const vk::raii::CommandBuffer& cmd, size_t object) const;

  // The vertex input of SceneVertex for GraphicsPipelineDesc (locations 0, 1, 2).
  static uint32_t vertex_stride() { return sizeof(SceneVertex); }
  static std::vector<vk::VertexInputAttributeDescription> vertex_attributes();

 private:
  struct ObjectBuffers {
    Buffer vertices;
    Buffer indices;
    uint32_t index_count = 0;
  };
  std::vector<ObjectBuffers> objects_;
};

}  // namespace rayfold::gpu
