#pragma once
// How an object's mesh uvs reach its chart's texture (docs/design.md, "Charts"): the branch cut,
// the affine map and the addressing — what a raster needs to draw an object through its chart.
// Inference computes it (Chart), the content model stores it as is (codec::BlockChart), the object
// raster draws with it (object_raster.h). Header-only, without Vulkan, like filter_mode.h, so the
// codec stores it while linking only core and image (its sanitizer build stays small).

#include <glm/mat3x2.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace rayfold::gpu {

struct ChartMapping {
  // Branch cut, applied to each vertex's uv before the affine map: a coordinate below the cut
  // moves up one period (u < cut.x → u + 1), so the visible part of a wrapping dimension becomes
  // one interval. cut_u/cut_v say whether the dimension is cut at all.
  bool cut_u = false;
  bool cut_v = false;
  glm::vec2 cut{0.0f};
  // (u, v, 1) after the cut → normalized coordinates of the width×height texture: the used
  // region is [0, used_width/width]×[0, used_height/height].
  glm::mat3x2 uv_to_texture{1, 0, 0, 1, 0, 0};
  // The dimension kept its period (no gap to cut in): the map along it is (u, v) ↦ u, the used
  // region is the whole axis, and the sampler must repeat along it.
  bool wraps_u = false;
  bool wraps_v = false;

  glm::vec2 cut_uv(glm::vec2 uv) const {
    if (cut_u && uv.x < cut.x) uv.x += 1.0f;
    if (cut_v && uv.y < cut.y) uv.y += 1.0f;
    return uv;
  }
  // Normalized texture coordinates of a vertex uv.
  glm::vec2 texture_coordinates(glm::vec2 uv) const { return uv_to_texture * glm::vec3(cut_uv(uv), 1.0f); }
};

}  // namespace rayfold::gpu
