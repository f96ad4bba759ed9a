#pragma once
// Captures an object's rendering matrix by texel identifiers (thesis 3.4;
// docs/design.md, "Rendering matrix and capture"). Each pass renders the object with a probe
// texture: channel R is 1 at the probed texels and 0 elsewhere, channels G,B hold at *every* texel
// the identifier of the probed texel whose filter neighbourhood it lies in (split over two channels
// so each stays below 2^16, where lavapipe's normalized anisotropic filter keeps it integral),
// channel A a check code of that identifier. A pixel's R is then the filter weight of one texel,
// and G,B name its column. Probed texels are spaced so no two neighbourhoods meet in one footprint:
// every 6th texel on every 3rd level for trilinear (6·6·3 = 108 passes whatever the texture size),
// every 3rd texel of level 0 for bilinear (9 passes). These two filters return a constant region's
// value exactly, so a pass can probe three texels side by side instead: R, G and B weigh them and
// A names their cell in one channel, whose spacing along x grows by 2 (trilinear 8·6·3/3 = 54
// passes, bilinear 2·3 = 6). Anisotropic filtering (one level per pixel,
// an unbounded footprint) measures each pixel's footprint first and captures pixels in pass sets by
// the spacing they need, so a few grazing silhouette pixels pay for their wide spacing alone
// instead of setting it for every pixel. Its sets probe two texels side by side a pass (R and B
// weigh them, G names their cell among the pass's few, below 2^16, and A checks the name), which
// halves their passes for a spacing one texel wider along x; a set sparse in its rectangle shades
// only its pixels' 2×2 quads (the depth buffer blocks the rest). Where the check channel still
// reports a collision, only the pixels it names are captured again, spaced wider.
// Along a texture dimension the sampler repeats (a chart's wraps_u / wraps_v) a footprint can
// straddle the seam, so neighbourhoods are cyclic (distance modulo the level size) and the
// spacing must tile every level's period: every 8th texel for trilinear (8·6·3 = 144 passes with
// one repeating dimension, 8·8·3 = 192 with two, a third of that clustered), every 4th for
// bilinear (every 8th clustered), and the anisotropic
// spacing rounded up to a divisor of the levels (a power of two). A level narrower than the
// spacing holds one probe per pass, whose neighbourhood is the whole level.

#include <cstdint>
#include <optional>
#include <vector>

#include <glm/mat3x2.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>

#include "engine/gpu/context.h"
#include "engine/gpu/gpu_image.h"
#include "engine/gpu/object_raster.h"
#include "engine/gpu/pipeline.h"
#include "engine/gpu/sampler.h"
#include "engine/infer/rendering_matrix.h"

namespace rayfold {

struct CaptureRequest {
  size_t object = 0;
  uint32_t texture_width = 64;
  uint32_t texture_height = 64;
  gpu::FilterMode filter = gpu::FilterMode::Trilinear;
  uint32_t image_width = 640;  // the pixel grid of the rows (supersampled resolution)
  uint32_t image_height = 480;
  // Chart transform of texture coordinates: (u', v') = M·(u, v, 1). Identity by default.
  glm::mat3x2 uv_transform{1, 0, 0, 1, 0, 0};
  // Sampler addressing per texture axis: Repeat along a dimension the chart keeps periodic.
  gpu::AddressMode address_u = gpu::AddressMode::Clamp;
  gpu::AddressMode address_v = gpu::AddressMode::Clamp;
  // Anisotropic filtering: one first pass set for every pixel, at this probe spacing on both axes,
  // instead of sets by each pixel's measured need (0). Pixels whose footprints reach past it are
  // captured again in wider sets of their own, so the rows are the same and only the passes change.
  uint32_t first_spacing = 0;
  // Three probes to a pass for trilinear, bilinear and nearest filtering, two for the anisotropic
  // filter's pass sets by spacing, where the layout allows it (false: one, the plain scheme the
  // clustered rows are tested against).
  bool clustered_probes = true;
};

struct CaptureStats {
  uint32_t renderings = 0;                                   // probe passes (excluding the depth pre-pass)
  uint32_t spacing_x = 0, spacing_y = 0, level_spacing = 0;  // the widest footprint's (anisotropic), else the grid's
  uint32_t pass_sets = 0;                                    // pixel sets captured by passes of their own grid
  // Pixels captured outside the object's main pass set (the one of most pixels): anisotropic
  // footprints wider than most, and ones that reached past the spacing their measured spread
  // asked for and were captured again.
  uint32_t wide_pixels = 0;
  uint32_t masked_sets = 0;  // pass sets sparse enough in their rectangle to shade their pixels' quads alone
  double seconds = 0.0;
};

class TexelIdCapture {
 public:
  TexelIdCapture(gpu::Context& context, const Scene& scene);

  // A of one object as the scene is posed now, seen from `camera`; only pixels where the object
  // is the visible surface (whole-scene depth pre-pass) become rows.
  RenderingMatrix capture(const Scene& scene, const Camera& camera, const CaptureRequest& request,
                          CaptureStats* stats = nullptr);

  // The same object rendered through the same pipeline with texture `texels` (RGBA per column of
  // the request's TexelLayout): the picture A·x must reproduce.
  Image render_textured(const Scene& scene, const Camera& camera, const CaptureRequest& request,
                        const std::vector<glm::vec4>& texels);

 private:
  TexelLayout layout_for(const CaptureRequest& request) const;

  gpu::Context& context_;
  // Probe passes draw the object with the reference raster's and playback's own pipeline.
  gpu::ObjectRaster raster_;
  gpu::ComputePipeline compact_pipeline_;
};

}  // namespace rayfold
