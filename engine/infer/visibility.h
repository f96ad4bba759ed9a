#pragma once
// Which triangle is the visible surface at each pixel centre of a posed scene (thesis 3.2): the
// whole scene rasterized with depth into an R32_UINT target that holds a scene-wide triangle
// number + 1, so one render separates each object's visible triangles from its occluded and
// off-screen ones.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "engine/gpu/context.h"
#include "engine/gpu/pipeline.h"
#include "engine/gpu/render_target.h"
#include "engine/gpu/scene_geometry.h"
#include "engine/scene/scene.h"

namespace rayfold {

struct TriangleIdImage {
  uint32_t width = 0;
  uint32_t height = 0;
  // Row-major, top row first: 0 where nothing is drawn, else TriangleNumbering's id.
  std::vector<uint32_t> ids;
};

// Scene-wide triangle numbers: object k's primitive p is first[k] + p, written as that + 1.
struct TriangleNumbering {
  std::vector<uint32_t> first;  // per object, then the scene's triangle count

  explicit TriangleNumbering(const Scene& scene);
  uint32_t id(size_t object, uint32_t primitive) const { return first[object] + primitive + 1; }
  // The object a nonzero id belongs to, and its primitive there.
  size_t object_of(uint32_t id) const;
  uint32_t primitive_of(uint32_t id, size_t object) const { return id - 1 - first[object]; }
};

class TriangleIdRaster {
 public:
  // Uploads the scene's meshes once; render() then takes any pose of the same scene.
  TriangleIdRaster(gpu::Context& context, const Scene& scene);

  TriangleIdImage render(const Scene& posed, const Camera& camera, uint32_t width, uint32_t height);
  const TriangleNumbering& numbering() const { return numbering_; }

 private:
  gpu::Context& context_;
  TriangleNumbering numbering_;
  gpu::SceneGeometry geometry_;
  gpu::GraphicsPipeline pipeline_;
  std::optional<gpu::RenderTarget> target_;  // kept while the size stays the same
};

}  // namespace rayfold
