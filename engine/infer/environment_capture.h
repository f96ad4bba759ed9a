#pragma once
// Captures the rendering matrix of an environment-mapped object (docs/design.md, "Environment
// maps"; thesis 5.4): the object drawn through a cube map, each vertex's lookup vector the hit of
// its reflected view ray on an impostor minus the map's origin (object_envmap.vert), so a row per
// pixel where the object is the visible surface and a column per texel of any face and MIP level.
// The same probe passes as textures (probe_passes.h), with the cube's own neighbourhoods: a pass
// probes one face on the levels of one level phase (every 3rd level, a grid of every 6th texel,
// as trilinear texture capture does), and since the sampler's seamless filtering reaches across a
// face's edges, a probe's neighbourhood continues onto the four adjacent faces as if they were
// unfolded into its plane (Vulkan's cube edge handling), 3 texels of the probed level deep. The
// opposite face is never in one footprint with it, which is why a pass probes one face: two
// faces' neighbourhoods would meet on a face adjacent to both. Pixels where two neighbourhoods
// still meet are captured again with the grid spaced twice as wide.

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec4.hpp>

#include "engine/gpu/context.h"
#include "engine/gpu/object_raster.h"
#include "engine/gpu/pipeline.h"
#include "engine/infer/rendering_matrix.h"
#include "engine/scene/impostor.h"
#include "engine/scene/scene.h"

namespace rayfold {

struct EnvironmentCaptureRequest {
  size_t object = 0;
  uint32_t face_size = 64;     // a power of two; every level down to 1×1 is an unknown
  Impostor impostor;           // what reflected rays are intersected with, and the map's origin
  float lod_bias = 0.0f;       // added to the sampler's level of detail: glossy reflectors blur
  uint32_t image_width = 640;  // the pixel grid of the rows (supersampled resolution)
  uint32_t image_height = 480;
};

struct EnvironmentCaptureStats {
  uint32_t renderings = 0;  // probe passes
  uint32_t rounds = 0;      // pass sets: 1, plus one per widening of the grid
  uint32_t recaptured_pixels = 0;
  double seconds = 0.0;
};

class EnvironmentCapture {
 public:
  EnvironmentCapture(gpu::Context& context, const Scene& scene);

  // A of the object as the scene is posed now, seen from `camera` (the cube layout of
  // TexelLayout::cube_chain); only pixels where the object is the visible surface are rows.
  RenderingMatrix capture(const Scene& scene, const Camera& camera, const EnvironmentCaptureRequest& request,
                          EnvironmentCaptureStats* stats = nullptr);

  // The object rendered through the same pipeline with cube map `texels` (RGBA per column of the
  // request's layout): the picture A·x must reproduce.
  Image render(const Scene& scene, const Camera& camera, const EnvironmentCaptureRequest& request,
               std::span<const glm::vec4> texels);

 private:
  gpu::Context& context_;
  gpu::ObjectRaster raster_;
  gpu::ComputePipeline compact_pipeline_;
};

}  // namespace rayfold
