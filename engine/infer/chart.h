#pragma once
// Texture domains per object and parameter block (docs/design.md, "Charts", thesis 3.2). From the
// block's samples rasterized with triangle identifiers, a chart is chosen in six steps:
//  1. the visible triangles of the object, with their covered pixels, over all samples;
//  2. for a texture dimension that wraps, the branch cut moved into the largest gap of the
//     visible texture extents (if there is none the dimension keeps wrapping);
//  3. the affine map of texture coordinates closest to an isometry (equation 3.1);
//  4. scaling along the direction of largest stretch until the texture→screen Jacobian's largest
//     singular value over every covered pixel is below a threshold;
//  5. rotation onto the minimum-area rectangle around the visible texture;
//  6. the resolution: the used rectangle inside the next power of two, reduced per object.
// The result is one affine map of (u, v) — six numbers — plus sizes, which is what capture
// (CaptureRequest::uv_transform, texture_width/height) and the player consume; the branch cut is
// applied to the mesh by gpu::with_branch_cut (engine/gpu/object_raster.h).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include <glm/mat3x2.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "engine/gpu/chart_mapping.h"
#include "engine/gpu/context.h"
#include "engine/infer/visibility.h"
#include "engine/scene/scene.h"

namespace rayfold {

struct ChartSettings {
  // Largest allowed stretch of a texel on screen (pixels per texel in any direction).
  double max_singular_value = 1.25;
  // Per-object resolution reduction: the texture is scaled by 2^-k after the bound is met.
  uint32_t reduction_exponent = 0;
  // Texel cap: the stretch bound sets the resolution by the nearest part of the object, so a
  // floor seen at grazing angles gets far more texels than pixels, unknowns only the pyramidal
  // term decides. When positive, the reduction grows (up to kMaxReductionExponent) until the used
  // texels are at most this many times the pixels the object covers per sample of the block.
  double max_texels_per_pixel = 0.0;
  // Texels between the visible texture and the used region's edge, so a bilinear footprint at
  // the visible border stays inside the used (stored) texels.
  double margin_texels = 0.5;
  // Largest texture side; a chart that would need more is scaled down and reports the stretch.
  uint32_t max_texture_size = 8192;
  // Whether u and v wrap; unset, it is detected from the mesh (detect_texture_wrap).
  std::optional<bool> wrap_u;
  std::optional<bool> wrap_v;
  // Gauss-Newton steps refining equation 3.1 after its linear least-squares start.
  int isometry_iterations = 20;
};

// The most halvings the texel cap applies.
constexpr uint32_t kMaxReductionExponent = 16;

struct Chart {
  // Branch cut, affine map of (u, v) into the texture and addressing: what the raster draws with.
  gpu::ChartMapping mapping;
  uint32_t width = 0;  // power-of-two texture
  uint32_t height = 0;
  uint32_t used_width = 0;  // used region, starting at texel 0
  uint32_t used_height = 0;
  // Largest singular value of the texture→screen Jacobian (pixels per texel) over every covered
  // pixel of the block, at the final resolution: above the bound only through reduction_exponent
  // or max_texture_size.
  double max_singular_value = 0.0;
  size_t visible_triangles = 0;     // 0: no sample sees the object; the caller skips it
  size_t degenerate_triangles = 0;  // visible, without texture area: outside the stretch bound
  size_t covered_pixels = 0;        // summed over the block's samples
  uint32_t reduction_exponent = 0;  // the settings' one, or the larger one the texel cap chose
};

// Rule: a dimension wraps when the mesh closes on itself across it, i.e. at least two vertex
// pairs share a position (to 1e-6 of the mesh's size) while their coordinate in that dimension
// differs by one period (1, to 1e-4) and the other coordinate agrees (to 1e-4) — the duplicated
// seam of a surface of revolution.
struct TextureWrap {
  bool u = false;
  bool v = false;
};
TextureWrap detect_texture_wrap(const Mesh& mesh);

// Where to cut a period [start, start + 1) so the union of `intervals` (visible extents, inside
// the period) becomes one interval: the middle of the largest gap between them, or `start` itself
// when the largest gap already contains the seam. None when no gap is wider than `min_gap`.
std::optional<double> branch_cut_position(std::vector<glm::dvec2> intervals, double start, double min_gap);

// Accumulates what the samples of one parameter block show of every object, then gives each
// object's chart. One triangle-ID render per sample serves all objects. base_scene must outlive
// the builder: its meshes are read again when a chart is made.
class ChartBuilder {
 public:
  ChartBuilder(gpu::Context& context, const Scene& base_scene, uint32_t image_width, uint32_t image_height);
  ~ChartBuilder();
  ChartBuilder(const ChartBuilder&) = delete;
  ChartBuilder& operator=(const ChartBuilder&) = delete;

  // One sample of the block, as the scene is posed for it (a copy of base_scene, re-posed).
  void add_sample(const Scene& posed, const Camera& camera);
  size_t sample_count() const { return samples_; }
  // Forgets the samples: the next block starts.
  void clear();

  Chart chart(size_t object, const ChartSettings& settings = {}) const;

 private:
  struct Observations;
  const Scene& scene_;
  uint32_t image_width_;
  uint32_t image_height_;
  TriangleIdRaster raster_;
  size_t samples_ = 0;
  std::vector<std::unique_ptr<Observations>> objects_;  // null while an object is unseen
};

// One object's chart from a block given as posed copies of the scene.
Chart compute_chart(gpu::Context& context, const Scene& base_scene, size_t object, std::span<const Scene> posed_block,
                    const Camera& camera, uint32_t image_width, uint32_t image_height,
                    const ChartSettings& settings = {});

}  // namespace rayfold
