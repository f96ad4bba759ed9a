#include "engine/infer/visibility.h"

#include <algorithm>
#include <cstddef>
#include <limits>

#include "engine/core/error.h"

namespace rayfold {
namespace {

// Mirrors the block of shaders/include/triangle_id.glsl (the asserts state the offsets GLSL gives
// it). The block ends at byte 68; the struct pads it to the 80 bytes the pipeline declares.
struct TriangleIdPush {
  glm::mat4 clip_from_object;
  uint32_t first_triangle;
  uint32_t padding[3];
};
static_assert(sizeof(TriangleIdPush) == 80);
static_assert(offsetof(TriangleIdPush, clip_from_object) == 0);
static_assert(offsetof(TriangleIdPush, first_triangle) == 64);

gpu::GraphicsPipelineDesc triangle_id_pipeline() {
  return {.vertex_shader = "triangle_id.vert",
          .fragment_shader = "triangle_id.frag",
          .color_formats = {vk::Format::eR32Uint},
          .depth_format = vk::Format::eD32Sfloat,
          .vertex_stride = gpu::SceneGeometry::vertex_stride(),
          .attributes = gpu::SceneGeometry::vertex_attributes(),
          .bindings = {},
          .push_constant_bytes = sizeof(TriangleIdPush)};
}

}  // namespace

TriangleNumbering::TriangleNumbering(const Scene& scene) {
  uint64_t count = 0;
  for (const Object& object : scene.objects) {
    first.push_back(static_cast<uint32_t>(count));
    count += object.mesh.triangle_count();
    // Ids are count + 1 in 32 bits, 0 meaning "none".
    if (count >= std::numeric_limits<uint32_t>::max())
      throw bad_input("scene has {} triangles, too many to number", count);
  }
  first.push_back(static_cast<uint32_t>(count));
}

size_t TriangleNumbering::object_of(uint32_t id) const {
  // The last object whose first number is ≤ id − 1; empty objects share a number and are skipped.
  const auto it = std::upper_bound(first.begin(), first.end() - 1, id - 1);
  return static_cast<size_t>(it - first.begin()) - 1;
}

TriangleIdRaster::TriangleIdRaster(gpu::Context& context, const Scene& scene)
    : context_(context), numbering_(scene), geometry_(context, scene), pipeline_(context, triangle_id_pipeline()) {}

TriangleIdImage TriangleIdRaster::render(const Scene& posed, const Camera& camera, uint32_t width, uint32_t height) {
  if (posed.objects.size() + 1 != numbering_.first.size())
    throw internal_error("posed scene has {} objects, the raster {}", posed.objects.size(),
                         numbering_.first.size() - 1);
  if (!target_ || target_->width() != width || target_->height() != height)
    target_.emplace(context_, width, height, std::vector<vk::Format>{vk::Format::eR32Uint}, true);
  const glm::mat4 clip_from_world =
      posed.projection_matrix(camera, float(width) / float(height)) * posed.view_matrix(camera);
  context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    target_->begin(cmd);
    pipeline_.bind(cmd, gpu::DescriptorWrites(), width, height);
    for (size_t i = 0; i < posed.objects.size(); ++i) {
      pipeline_.push_constants(cmd, TriangleIdPush{clip_from_world * posed.object_to_world(posed.objects[i]),
                                                   numbering_.first[i],
                                                   {0, 0, 0}});
      geometry_.draw(cmd, i);
    }
    target_->end(cmd);
  });
  return {width, height, target_->read_uint(context_, 0)};
}

}  // namespace rayfold
