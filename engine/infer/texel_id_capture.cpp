#include "engine/infer/texel_id_capture.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstring>

#include <glm/mat4x4.hpp>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/core/timing.h"
#include "shaders/constants.h"  // generated from shaders/include/*.glsl

namespace rayfold {
namespace {

using gpu::FilterMode;

// Mirrors shaders/include/capture_compact.glsl; the asserts state the offsets GLSL gives it.
struct CompactParams {
  uint32_t width;         // of the whole target: pixel indices are y·width + x
  uint32_t x0, y0, w, h;  // the rectangle to scan
};
static_assert(sizeof(CompactParams) == 20);
static_assert(offsetof(CompactParams, width) == 0);
static_assert(offsetof(CompactParams, x0) == 4);
static_assert(offsetof(CompactParams, y0) == 8);
static_assert(offsetof(CompactParams, w) == 12);
static_assert(offsetof(CompactParams, h) == 16);

// The pixels the object can cover: its vertices' projections, widened by two pixels for the
// rasterizer's and the filter's reach, clamped to the target. The whole target when a vertex
// lies at or behind the eye plane, where projection no longer bounds it.
vk::Rect2D screen_rectangle(const Mesh& mesh, const glm::mat4& clip_from_object, uint32_t width, uint32_t height) {
  const vk::Rect2D whole{{0, 0}, {width, height}};
  if (mesh.positions.empty()) return whole;
  glm::vec2 lo(INFINITY), hi(-INFINITY);
  for (const glm::vec3& p : mesh.positions) {
    const glm::vec4 c = clip_from_object * glm::vec4(p, 1.0f);
    if (!(c.w > 1e-6f)) return whole;
    const glm::vec2 pixel = (glm::vec2(c) / c.w * 0.5f + 0.5f) * glm::vec2(width, height);
    lo = glm::min(lo, pixel);
    hi = glm::max(hi, pixel);
  }
  const auto x0 = static_cast<int64_t>(std::floor(std::clamp(lo.x - 2.0f, 0.0f, float(width))));
  const auto y0 = static_cast<int64_t>(std::floor(std::clamp(lo.y - 2.0f, 0.0f, float(height))));
  const auto x1 = static_cast<int64_t>(std::ceil(std::clamp(hi.x + 2.0f, 0.0f, float(width))));
  const auto y1 = static_cast<int64_t>(std::ceil(std::clamp(hi.y + 2.0f, 0.0f, float(height))));
  // Off screen: one pixel, which the object cannot cover, keeps the pass well formed.
  if (x1 <= x0 || y1 <= y0) return {{0, 0}, {1, 1}};
  return {{int32_t(x0), int32_t(y0)}, {uint32_t(x1 - x0), uint32_t(y1 - y0)}};
}

uint32_t check_code(uint32_t id) { return ((id * 2654435761u) >> 16) & 0xFFFFu; }

// Which texels one pass probes: a grid of spacing (sx, sy) at offset (ox, oy) on the levels
// ≡ phase (mod level_spacing). Along an axis that wraps the grid is cyclic.
struct ProbeGrid {
  uint32_t sx, sy, ox, oy;
  uint32_t level_spacing, phase;
  bool wrap_x = false, wrap_y = false;
};

// Nearest grid coordinate to texel coordinate t on an axis of `size` texels, or -1 if the
// grid has no point on this axis. On a wrapping axis distance is taken modulo `size`: the
// spacing then divides `size` (periodic grid) or exceeds it (one point, nearest to every texel).
int nearest_grid(double t, uint32_t spacing, uint32_t offset, uint32_t size, bool wraps) {
  if (offset >= size) return -1;
  if (wraps) {
    if (size <= spacing) return static_cast<int>(offset);
    const double g = offset + spacing * std::round((t - offset) / spacing);
    const int64_t n = static_cast<int64_t>(g) % static_cast<int64_t>(size);
    return static_cast<int>(n < 0 ? n + size : n);
  }
  const double k = std::round((t - offset) / spacing);
  const double last = std::floor(double(size - 1 - offset) / spacing);
  return static_cast<int>(offset + spacing * std::clamp(k, 0.0, last));
}

// Probe spacing along an axis that repeats, at least `minimum`. The grid must tile the period of
// every level: otherwise the neighbourhood of the last probe of a level and that of its first
// meet across the wrap, closer than the spacing, and a footprint straddling the seam mixes them.
// So the smallest spacing that divides every level it does not exceed (a level no wider than the
// spacing holds a single probe, nearest to all its texels cyclically); rounding down instead
// would shrink the neighbourhoods below what the filter needs. For the power-of-two textures of
// charts this is the next power of two: 4 for bilinear, 8 for trilinear, and for anisotropic
// filtering the footprint's spacing rounded up. It never exceeds the widest level.
uint32_t wrapping_spacing(uint32_t minimum, const TexelLayout& layout, bool x_axis) {
  for (uint32_t spacing = std::max(minimum, 1u);; ++spacing) {
    bool tiles = true;
    for (uint32_t m = 0; m < layout.levels && tiles; ++m) {
      const uint32_t size = x_axis ? layout.level_width(m) : layout.level_height(m);
      tiles = size <= spacing || size % spacing == 0;
    }
    if (tiles) return spacing;
  }
}

// The probe texture of one pass, every level, in TexelLayout order.
std::vector<glm::vec4> probe_texels(const TexelLayout& layout, const ProbeGrid& grid) {
  std::vector<glm::vec4> texels(layout.texel_count(), glm::vec4(0.0f));
  for (uint32_t m = 0; m < layout.levels; ++m) {
    // The probed level whose neighbourhoods this level's texels belong to: itself, or the
    // adjacent probed level (trilinear mixes each probed level with one neighbour).
    int l = static_cast<int>(m);
    if (grid.level_spacing > 1) {
      const int r = static_cast<int>((m + grid.level_spacing - grid.phase) % grid.level_spacing);
      if (r == 1) l = static_cast<int>(m) - 1;                                              // just above a probed level
      else if (r == static_cast<int>(grid.level_spacing) - 1) l = static_cast<int>(m) + 1;  // just below one
      else if (r != 0) continue;                                                            // touches no probed level
      if (l < 0 || l >= static_cast<int>(layout.levels)) continue;
    }
    const uint32_t lw = layout.level_width(static_cast<uint32_t>(l)),
                   lh = layout.level_height(static_cast<uint32_t>(l));
    const uint32_t mw = layout.level_width(m), mh = layout.level_height(m);
    for (uint32_t y = 0; y < mh; ++y)
      for (uint32_t x = 0; x < mw; ++x) {
        // Texel centre in level l's texel coordinates.
        const double tx = (x + 0.5) * lw / mw - 0.5, ty = (y + 0.5) * lh / mh - 0.5;
        const int gx = nearest_grid(tx, grid.sx, grid.ox, lw, grid.wrap_x),
                  gy = nearest_grid(ty, grid.sy, grid.oy, lh, grid.wrap_y);
        if (gx < 0 || gy < 0) continue;
        const uint32_t id =
            layout.column(static_cast<uint32_t>(l), static_cast<uint32_t>(gx), static_cast<uint32_t>(gy));
        const bool probed = static_cast<int>(m) == l && static_cast<int>(x) == gx && static_cast<int>(y) == gy;
        texels[layout.column(m, x, y)] = glm::vec4(probed ? 1.0f : 0.0f, static_cast<float>(id & 0xFFFFu),
                                                   static_cast<float>(id >> 16), static_cast<float>(check_code(id)));
      }
  }
  return texels;
}

// Per texel: its own coordinates and their squares in its level's units, so a render gives each
// pixel's footprint mean and variance (the filter is linear and normalized). With `shift_x` /
// `shift_y` the coordinate starts half a level further, cyclically: a footprint straddling the
// seam of a repeating axis, whose variance the plain coordinates overstate by the whole period,
// is then measured correctly.
std::vector<glm::vec4> moment_texels(const TexelLayout& layout, bool shift_x = false, bool shift_y = false) {
  std::vector<glm::vec4> texels(layout.texel_count());
  for (uint32_t m = 0; m < layout.levels; ++m) {
    const uint32_t w = layout.level_width(m), h = layout.level_height(m);
    for (uint32_t y = 0; y < h; ++y)
      for (uint32_t x = 0; x < w; ++x) {
        const float cx = float(shift_x ? (x + w / 2) % w : x), cy = float(shift_y ? (y + h / 2) % h : y);
        texels[layout.column(m, x, y)] = glm::vec4(cx, cx * cx, cy, cy * cy);
      }
  }
  return texels;
}

// One (pixel, column, weight) entry of A as a probe pass found it.
struct CaptureEntry {
  uint32_t pixel, column;
  float weight;
};

// A spacing that is enough along a clamped axis, made cyclic along a repeating one.
uint32_t axis_spacing(uint32_t minimum, const TexelLayout& layout, bool wraps, bool x_axis) {
  return wraps ? wrapping_spacing(minimum, layout, x_axis) : minimum;
}

// The probe grid a filter needs, at offset 0 and phase 0 (the passes step through the others).
// Anisotropic filtering measures the footprint's spread per axis first, by rendering texel
// coordinates and squares; along a repeating axis also with the coordinates shifted half a
// level, keeping per pixel the smaller variance (only a footprint across the seam differs, and
// then only the shifted one is right). Those renders count in `renderings`.
ProbeGrid choose_probe_grid(TexelIdCapture& capture, const Scene& scene, const Camera& camera,
                            const CaptureRequest& request, const TexelLayout& layout, uint32_t& renderings) {
  const bool wrap_x = request.address_u == gpu::AddressMode::Repeat,
             wrap_y = request.address_v == gpu::AddressMode::Repeat;
  auto spacing_x = [&](uint32_t s) { return axis_spacing(s, layout, wrap_x, true); };
  auto spacing_y = [&](uint32_t s) { return axis_spacing(s, layout, wrap_y, false); };
  ProbeGrid grid{};
  switch (request.filter) {
    case FilterMode::Nearest:
    case FilterMode::Bilinear: grid = {spacing_x(3), spacing_y(3), 0, 0, 1, 0}; break;
    case FilterMode::Trilinear: grid = {spacing_x(6), spacing_y(6), 0, 0, 3, 0}; break;
    case FilterMode::Anisotropic: {
      const Image moments = capture.render_textured(scene, camera, request, moment_texels(layout));
      ++renderings;
      std::optional<Image> shifted;
      if (wrap_x || wrap_y) {
        shifted = capture.render_textured(scene, camera, request, moment_texels(layout, wrap_x, wrap_y));
        ++renderings;
      }
      double spread_x = 0, spread_y = 0;
      for (size_t i = 0; i < moments.pixel_count(); ++i) {
        const glm::vec4 p = moments.pixels()[i];
        double var_x = double(p.y) - double(p.x) * p.x, var_y = double(p.w) - double(p.z) * p.z;
        if (shifted) {
          const glm::vec4 q = shifted->pixels()[i];
          if (wrap_x) var_x = std::min(var_x, double(q.y) - double(q.x) * q.x);
          if (wrap_y) var_y = std::min(var_y, double(q.w) - double(q.z) * q.z);
        }
        spread_x = std::max(spread_x, std::sqrt(std::max(0.0, var_x)));
        spread_y = std::max(spread_y, std::sqrt(std::max(0.0, var_y)));
      }
      auto spacing = [](double spread) { return std::max(3u, static_cast<uint32_t>(std::ceil(6.0 * spread)) + 3u); };
      grid = {spacing_x(spacing(spread_x)), spacing_y(spacing(spread_y)), 0, 0, 1, 0};
      break;
    }
  }
  grid.wrap_x = wrap_x;
  grid.wrap_y = wrap_y;
  return grid;
}

// One probe pass after another over the depth pre-pass in `target`: the object drawn with the
// pass's probe texture, then capture_compact.comp turning its pixels into entries on the device.
// Passes draw and scan only the object's rectangle on screen: a small object's thousands of
// anisotropic passes would otherwise clear and compact the whole target each time.
class ProbePasses {
 public:
  ProbePasses(gpu::Context& context, gpu::ObjectRaster& raster, const gpu::ComputePipeline& compact_pipeline,
              const Scene& scene, const glm::mat4& clip_from_world, const CaptureRequest& request,
              const TexelLayout& layout, gpu::RenderTarget& target)
      : context_(context),
        raster_(raster),
        compact_pipeline_(compact_pipeline),
        scene_(scene),
        clip_from_world_(clip_from_world),
        request_(request),
        layout_(layout),
        target_(target),
        entries_(context, size_t{target.width()} * target.height() * sizeof(glm::uvec4),
                 vk::BufferUsageFlagBits::eStorageBuffer, gpu::MemoryUse::Readback),
        counters_(context, 2 * sizeof(uint32_t), vk::BufferUsageFlagBits::eStorageBuffer, gpu::MemoryUse::Readback),
        sampler_(gpu::make_sampler(context, request.filter, request.address_u, request.address_v)),
        texture_(context,
                 gpu::ImageDesc{.format = gpu::kObjectRasterFormat,
                                .width = layout.width,
                                .height = layout.height,
                                .mip_levels = layout.levels,
                                .usage = vk::ImageUsageFlagBits::eSampled | vk::ImageUsageFlagBits::eTransferDst}),
        staging_(context, texture_.level_chain_bytes(), vk::BufferUsageFlagBits::eTransferSrc, gpu::MemoryUse::Upload) {
    const Object& object = scene.objects[request.object];
    area_ =
        screen_rectangle(object.mesh, clip_from_world * scene.object_to_world(object), target.width(), target.height());
    compact_ = {target.width(), uint32_t(area_.offset.x), uint32_t(area_.offset.y), area_.extent.width,
                area_.extent.height};
  }

  // Runs one pass, appending its entries to `found`; false if two neighbourhoods collided in
  // some footprint (then nothing is appended).
  bool run(const ProbeGrid& grid, std::vector<CaptureEntry>& found) {
    const std::vector<glm::vec4> texels = probe_texels(layout_, grid);
    staging_.upload(context_, std::as_bytes(std::span(texels)));
    const uint32_t zero[2] = {0, 0};
    counters_.upload(context_, std::as_bytes(std::span(zero)));
    context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
      // Every level of the probe texture in the pass's own submission: one wait per pass, not
      // one per level, and no image or staging memory made anew.
      texture_.record_upload_levels(cmd, staging_.handle());
      raster_.record_textured(cmd, scene_, clip_from_world_, request_.object, request_.uv_transform, texture_, sampler_,
                              target_, area_);
      target_.color(0).transition(cmd, vk::ImageLayout::eGeneral);
      compact_pipeline_.bind(cmd, gpu::DescriptorWrites()
                                      .storage_image(0, target_.color(0))
                                      .storage_buffer(1, entries_)
                                      .storage_buffer(2, counters_));
      compact_pipeline_.push_constants(cmd, compact_);
      constexpr uint32_t group = glsl::capture_compact::kGroupSize;
      cmd.dispatch((compact_.w + group - 1) / group, (compact_.h + group - 1) / group, 1);
      gpu::barrier_to_host(cmd);
    });
    const auto count = counters_.download<uint32_t>(context_, 2);
    if (count[1] != 0) return false;
    const auto raw = entries_.download<glm::uvec4>(context_, count[0]);
    for (const glm::uvec4& e : raw) {
      float w;
      std::memcpy(&w, &e.z, sizeof w);
      found.push_back({e.x, e.y, w});
    }
    return true;
  }

 private:
  gpu::Context& context_;
  gpu::ObjectRaster& raster_;
  const gpu::ComputePipeline& compact_pipeline_;
  const Scene& scene_;
  const glm::mat4 clip_from_world_;
  const CaptureRequest& request_;
  const TexelLayout& layout_;
  gpu::RenderTarget& target_;
  gpu::Buffer entries_;
  gpu::Buffer counters_;
  vk::raii::Sampler sampler_;
  gpu::GpuImage texture_;  // the probe texture, rewritten by every pass
  gpu::Buffer staging_;    // its texels, every level, in TexelLayout order
  vk::Rect2D area_;
  CompactParams compact_{};
};

// Every pass of the grid: each probe offset on each level phase. Anisotropic filtering may have
// underestimated the filter's support; on a collision the grid widens and the passes start over.
std::vector<CaptureEntry> run_probe_passes(ProbePasses& passes, ProbeGrid& grid, const CaptureRequest& request,
                                           const TexelLayout& layout, uint32_t& renderings) {
  std::vector<CaptureEntry> found;
  for (;;) {
    found.clear();
    bool clean = true;
    for (uint32_t phase = 0; phase < grid.level_spacing && clean; ++phase)
      for (uint32_t oy = 0; oy < grid.sy && clean; ++oy)
        for (uint32_t ox = 0; ox < grid.sx && clean; ++ox) {
          clean = passes.run({grid.sx, grid.sy, ox, oy, grid.level_spacing, phase, grid.wrap_x, grid.wrap_y}, found);
          ++renderings;
        }
    if (clean) return found;
    if (request.filter != FilterMode::Anisotropic)
      throw internal_error("probe neighbourhoods collided under {} filtering", gpu::to_string(request.filter));
    grid.sx = axis_spacing(grid.sx * 2, layout, grid.wrap_x, true);
    grid.sy = axis_spacing(grid.sy * 2, layout, grid.wrap_y, false);
    log::debug("anisotropic capture: widening probe spacing to {}x{}", grid.sx, grid.sy);
  }
}

// The entries as A's rows, in a deterministic order whatever the device's atomics did: by pixel,
// then column.
RenderingMatrix compact_rows(std::vector<CaptureEntry> found, const TexelLayout& layout, uint32_t width,
                             uint32_t height) {
  std::sort(found.begin(), found.end(), [](const CaptureEntry& a, const CaptureEntry& b) {
    return a.pixel != b.pixel ? a.pixel < b.pixel : a.column < b.column;
  });
  RenderingMatrix A;
  A.image_width = width;
  A.image_height = height;
  A.texels = layout;
  A.column.reserve(found.size());
  A.weight.reserve(found.size());
  for (size_t i = 0; i < found.size(); ++i) {
    if (i == 0 || found[i].pixel != found[i - 1].pixel) {
      A.row_pixel.push_back(found[i].pixel);
      A.row_start.push_back(static_cast<uint32_t>(i));
    }
    A.column.push_back(found[i].column);
    A.weight.push_back(found[i].weight);
  }
  A.row_start.push_back(static_cast<uint32_t>(found.size()));
  return A;
}

}  // namespace

TexelIdCapture::TexelIdCapture(gpu::Context& context, const Scene& scene)
    : context_(context),
      raster_(context, scene),
      compact_pipeline_(context, "capture_compact.comp",
                        {vk::DescriptorType::eStorageImage, vk::DescriptorType::eStorageBuffer,
                         vk::DescriptorType::eStorageBuffer},
                        sizeof(CompactParams)) {}

TexelLayout TexelIdCapture::layout_for(const CaptureRequest& request) const {
  if (request.texture_width == 0 || request.texture_height == 0) throw internal_error("empty texture");
  TexelLayout layout = TexelLayout::full_chain(request.texture_width, request.texture_height);
  if (request.filter == FilterMode::Bilinear || request.filter == FilterMode::Nearest) {
    // These read level 0 only, so the other levels are not unknowns.
    layout.levels = 1;
    layout.level_offset.resize(1);
  }
  return layout;
}

Image TexelIdCapture::render_textured(const Scene& scene, const Camera& camera, const CaptureRequest& request,
                                      const std::vector<glm::vec4>& texels) {
  const TexelLayout layout = layout_for(request);
  if (texels.size() != layout.texel_count())
    throw internal_error("{} texels given, {} expected", texels.size(), layout.texel_count());
  const glm::mat4 clip_from_world =
      scene.projection_matrix(camera, float(request.image_width) / float(request.image_height)) *
      scene.view_matrix(camera);
  const gpu::GpuImage texture = gpu::upload_texture(context_, layout.width, layout.height, layout.levels, texels);
  const vk::raii::Sampler sampler = gpu::make_sampler(context_, request.filter, request.address_u, request.address_v);
  return raster_.render_textured(scene, clip_from_world, request.object, request.uv_transform, texture, sampler,
                                 request.image_width, request.image_height);
}

RenderingMatrix TexelIdCapture::capture(const Scene& scene, const Camera& camera, const CaptureRequest& request,
                                        CaptureStats* stats) {
  const auto start = Clock::now();
  if (request.object >= scene.objects.size())
    throw internal_error("capture of object {} of {}", request.object, scene.objects.size());
  const TexelLayout layout = layout_for(request);
  const uint32_t W = request.image_width, H = request.image_height;
  const glm::mat4 clip_from_world = scene.projection_matrix(camera, float(W) / float(H)) * scene.view_matrix(camera);

  // The whole scene's depth first, so only pixels where the object is visible become rows.
  gpu::RenderTarget target(context_, W, H, {gpu::kObjectRasterFormat}, true);
  raster_.render_depth(scene, clip_from_world, target);

  uint32_t renderings = 0;
  ProbeGrid grid = choose_probe_grid(*this, scene, camera, request, layout, renderings);
  ProbePasses passes(context_, raster_, compact_pipeline_, scene, clip_from_world, request, layout, target);
  RenderingMatrix A = compact_rows(run_probe_passes(passes, grid, request, layout, renderings), layout, W, H);

  if (stats) {
    stats->renderings = renderings;
    stats->spacing_x = grid.sx;
    stats->spacing_y = grid.sy;
    stats->level_spacing = grid.level_spacing;
    stats->seconds = seconds_since(start);
  }
  return A;
}

}  // namespace rayfold
