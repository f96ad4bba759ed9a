#pragma once
// Rasterizes a Scene with Vulkan: geometry and base-colour textures are uploaded once, then
// any camera and any node transforms (a parameter sample) can be drawn. The preview shading is
// Lambert under the scene's point lights — a look at scene and camera, not a gold render.

#include <cstdint>
#include <vector>

#include "engine/gpu/buffer.h"
#include "engine/gpu/gpu_image.h"
#include "engine/gpu/pipeline.h"
#include "engine/gpu/scene_geometry.h"
#include "engine/scene/scene.h"

namespace rayfold::gpu {

class SceneRaster {
 public:
  SceneRaster(Context& context, const Scene& scene);

  // Draws the scene as its nodes are now placed (Scene::world) from `camera` into a linear
  // RGBA32F image of width×height.
  Image render_preview(const Scene& scene, const Camera& camera, uint32_t width, uint32_t height);
  // The nearest object at each pixel centre, as index into Scene::objects + 1 (0: none), row-major
  // with the top row first: aliased silhouettes to check segmentation and imported masks against.
  std::vector<uint32_t> render_object_ids(const Scene& scene, const Camera& camera, uint32_t width, uint32_t height);

 private:
  Context& context_;
  SceneGeometry geometry_;
  std::vector<GpuImage> textures_;  // linear RGBA32F, one level
  GpuImage white_;                  // bound when a material has no texture
  vk::raii::Sampler sampler_ = nullptr;
};

}  // namespace rayfold::gpu
