#pragma once
// The device side of capture by texel identifiers, shared by textures (texel_id_capture.h) and
// environment maps (environment_capture.h): probe passes over a depth pre-pass, each drawing the
// object with a probe texture and compacting the pixels' probe weights into (pixel, column,
// weight) entries on the device, and those entries as the rows of A.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec4.hpp>

#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"
#include "engine/gpu/gpu_image.h"
#include "engine/gpu/object_raster.h"
#include "engine/gpu/pipeline.h"
#include "engine/gpu/render_target.h"
#include "engine/infer/rendering_matrix.h"
#include "engine/scene/scene.h"

namespace rayfold {

// The check channel's code of an identifier (capture_compact.comp computes the same).
inline uint32_t check_code(uint32_t id) { return ((id * 2654435761u) >> 16) & 0xFFFFu; }

// How a probe texture's channels report a pixel's probe weights, mirrored by
// shaders/capture_compact.comp (CompactParams::encoding).
enum class ProbeEncoding : uint32_t {
  // R weighs the one probe; G, B name its column in 16-bit halves and A checks them.
  Split = 0,
  // R, G, B weigh three probes side by side and A names the first one's column: for the filters
  // that return a constant region's value exactly, which then needs no check.
  Clustered = 1,
  // R and B weigh two probes side by side, G names their cell among the pass's cells and A checks
  // it: the anisotropic filter's normalization keeps a constant only to 1 ± ε, so the name must
  // stay small (below 2^16) and checked, and the host maps it back to a column.
  Paired = 2,
};

// One (pixel, column, weight) entry of A as a probe pass found it.
struct CaptureEntry {
  uint32_t pixel, column;
  float weight;
};

// How a pass draws the object with its probe texture, limited to a rectangle.
using ProbeDraw =
    std::function<void(const vk::raii::CommandBuffer&, const gpu::GpuImage& probe_texture, std::optional<vk::Rect2D>)>;

// The rectangle of the target that the mesh, placed by clip_from_object, can cover.
vk::Rect2D screen_rectangle(const Mesh& mesh, const glm::mat4& clip_from_object, uint32_t width, uint32_t height);

// Mirrors shaders/include/capture_compact.glsl; the asserts state the offsets GLSL gives it.
struct CompactParams {
  uint32_t width;         // of the whole target: pixel indices are y·width + x
  uint32_t x0, y0, w, h;  // the rectangle to scan
  uint32_t capacity;      // entries the entry buffer holds
  uint32_t encoding;      // ProbeEncoding
  uint32_t pass;          // the pass's index in its submission, written into each entry
};
static_assert(sizeof(CompactParams) == 32);
static_assert(offsetof(CompactParams, width) == 0);
static_assert(offsetof(CompactParams, x0) == 4);
static_assert(offsetof(CompactParams, y0) == 8);
static_assert(offsetof(CompactParams, w) == 12);
static_assert(offsetof(CompactParams, h) == 16);
static_assert(offsetof(CompactParams, capacity) == 20);
static_assert(offsetof(CompactParams, encoding) == 24);
static_assert(offsetof(CompactParams, pass) == 28);

// capture_compact.comp, which ProbePasses dispatches after every pass.
gpu::ComputePipeline make_compact_pipeline(gpu::Context& context);

// Probe passes over the depth pre-pass in `target`, many to a submission: each draws the object
// with its probe texture, then capture_compact.comp turns the selected pixels into entries on the
// device and flags those where two neighbourhoods met. Passes draw and scan only the rectangle
// around the selected pixels: a small object's thousands of anisotropic passes would otherwise
// clear and compact the whole target each time, and the pixels captured again are a few. Where
// the selected pixels are sparse in that rectangle (silhouette pixels along an edge), the depth
// buffer holds the pre-pass depth only in their 2×2 quads and 0 elsewhere, so the draw shades
// those quads alone: a wide footprint's fragment is the costly part of a pass, and a selected
// pixel's quad, hence its derivatives and footprint, is shaded as before.
class ProbePasses {
 public:
  // `draw` records one rendering of the object with the probe texture it is given, over the depth
  // pre-pass in `target`, limited to the rectangle given; `object_area` bounds the object on screen.
  ProbePasses(gpu::Context& context, const gpu::ComputePipeline& compact_pipeline, const TexelLayout& layout,
              gpu::RenderTarget& target, vk::Rect2D object_area, uint32_t probes_per_cell, ProbeDraw draw);

  // Every pixel of the object's rectangle on screen: what the first pass set captures.
  std::vector<uint32_t> object_pixels() const {
    std::vector<uint32_t> pixels;
    pixels.reserve(size_t{object_area_.extent.width} * object_area_.extent.height);
    for (uint32_t y = 0; y < object_area_.extent.height; ++y)
      for (uint32_t x = 0; x < object_area_.extent.width; ++x)
        pixels.push_back((object_area_.offset.y + y) * target_.width() + object_area_.offset.x + x);
    return pixels;
  }

  // The pixels (ascending target indices) whose entries the next passes find; their conflict
  // flags start clear.
  // `covered`, where known (else 0), is how many pixels a pass shades unmasked.
  void select(std::span<const uint32_t> pixels, uint32_t covered = 0);

  // Runs `passes` passes of one encoding, each reporting at most `probes` weights a pixel, as many
  // to a submission as the entry buffer (one entry per selected pixel and probe channel at most)
  // and the staging memory allow, appending their entries to `found`. `write(pass, texels)` writes
  // a pass's probe texture (every level, TexelLayout order); `column(pass, id)` maps the id an
  // entry carries to its column (the identity but for the paired encoding's cell names).
  void run(size_t passes, ProbeEncoding encoding, uint32_t probes,
           const std::function<void(size_t, std::span<glm::vec4>)>& write,
           const std::function<uint32_t(size_t, uint32_t)>& column, std::vector<CaptureEntry>& found);

  // Whether the passes since select() shade only the selected pixels' quads.
  bool masked() const { return masked_; }

  // Where the passes' time went: probe textures written on the host, the device's submissions,
  // the entries read back.
  struct Seconds {
    double probes = 0.0, device = 0.0, readback = 0.0;
  };
  const Seconds& seconds() const { return seconds_; }

  // The selected pixels (ascending) where a pass since select() met two neighbourhoods.
  std::vector<uint32_t> conflicted() const {
    std::vector<uint32_t> pixels;
    if (conflicts_ == 0) return pixels;
    const auto flags = conflicted_.download<uint32_t>(context_, pixel_count_);
    for (uint32_t p = 0; p < pixel_count_; ++p)
      if (flags[p] != 0) pixels.push_back(p);
    return pixels;
  }

 private:
  static void copy_depth(const vk::raii::CommandBuffer& cmd, gpu::GpuImage& from, gpu::GpuImage& to,
                         std::span<const vk::Rect2D> rects);

  // The depth the passes test against: the pre-pass's where the selected pixels' quads (2×2,
  // at even coordinates) cover at most half the drawn rectangle, or at most three quarters of
  // the `covered` pixels a pass would shade unmasked, 0 (nothing passes) in the rest of it;
  // otherwise the pre-pass's everywhere.
  void mask_depth(std::span<const uint32_t> pixels, uint32_t covered);

  static constexpr size_t kStagingBudget = size_t{64} << 20;  // bytes of probe textures in flight
  static constexpr size_t kMaxBatch = 64;                     // passes to a submission

  gpu::Context& context_;
  const gpu::ComputePipeline& compact_pipeline_;
  uint32_t texel_count_;  // of one probe texture
  gpu::RenderTarget& target_;
  ProbeDraw draw_;
  uint32_t pixel_count_;        // of the whole target
  uint32_t entries_per_pixel_;  // per pass: the probe channels a pixel reports
  uint32_t capacity_;           // entries: that many per target pixel
  gpu::Buffer entries_;
  gpu::Buffer counters_;
  gpu::Buffer selected_;    // per target pixel: 1 where the passes find entries
  gpu::Buffer conflicted_;  // per target pixel: 1 where two neighbourhoods met
  gpu::GpuImage texture_;   // the probe texture, rewritten by every pass
  size_t chain_bytes_;      // one probe texture, every level, in TexelLayout order
  uint32_t slots_;          // probe textures the staging buffer holds
  gpu::Buffer staging_;
  gpu::GpuImage prepass_depth_;  // the pre-pass's depth, which the target's is restored from
  bool masked_ = false;          // the target's depth blocks all but the selected pixels' quads
  vk::Rect2D object_area_{}, area_{};
  CompactParams compact_{};
  uint32_t selected_count_ = 0;
  uint64_t conflicts_ = 0;
  Seconds seconds_;
};

// The entries as A's rows, in a deterministic order whatever the device's atomics did: by pixel,
// then column.
RenderingMatrix compact_rows(std::vector<CaptureEntry> entries, const TexelLayout& layout, uint32_t width,
                             uint32_t height);

}  // namespace rayfold
