#include "engine/infer/texel_id_capture.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

#include <glm/mat4x4.hpp>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/core/timing.h"

namespace rayfold {
namespace {

using gpu::FilterMode;

constexpr vk::Format kColorFormat = vk::Format::eR32G32B32A32Sfloat;

struct CompactParams {
  uint32_t width;             // of the whole target: pixel indices are y·width + x
  uint32_t x0, y0, w, h;      // the rectangle to scan
};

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
      if (r == 1) l = static_cast<int>(m) - 1;                                 // just above a probed level
      else if (r == static_cast<int>(grid.level_spacing) - 1) l = static_cast<int>(m) + 1;  // just below one
      else if (r != 0) continue;                                               // touches no probed level
      if (l < 0 || l >= static_cast<int>(layout.levels)) continue;
    }
    const uint32_t lw = layout.level_width(static_cast<uint32_t>(l)), lh = layout.level_height(static_cast<uint32_t>(l));
    const uint32_t mw = layout.level_width(m), mh = layout.level_height(m);
    for (uint32_t y = 0; y < mh; ++y)
      for (uint32_t x = 0; x < mw; ++x) {
        // Texel centre in level l's texel coordinates.
        const double tx = (x + 0.5) * lw / mw - 0.5, ty = (y + 0.5) * lh / mh - 0.5;
        const int gx = nearest_grid(tx, grid.sx, grid.ox, lw, grid.wrap_x), gy = nearest_grid(ty, grid.sy, grid.oy, lh, grid.wrap_y);
        if (gx < 0 || gy < 0) continue;
        const uint32_t id = layout.column(static_cast<uint32_t>(l), static_cast<uint32_t>(gx), static_cast<uint32_t>(gy));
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


}  // namespace

gpu::GraphicsPipelineDesc object_raster_pipeline(const std::string& fragment, bool depth_write, std::vector<vk::DescriptorType> bindings) {
  return gpu::GraphicsPipelineDesc{.vertex_shader = "capture.vert",
                                   .fragment_shader = fragment,
                                   .color_formats = {kColorFormat},
                                   .depth_format = vk::Format::eD32Sfloat,
                                   .vertex_stride = gpu::SceneGeometry::vertex_stride(),
                                   .attributes = gpu::SceneGeometry::vertex_attributes(),
                                   .bindings = std::move(bindings),
                                   .push_constant_bytes = sizeof(ObjectPushConstants),
                                   .cull = vk::CullModeFlagBits::eNone,
                                   .depth_test = true,
                                   .depth_write = depth_write,
                                   .depth_compare = depth_write ? vk::CompareOp::eLess : vk::CompareOp::eLessOrEqual};
}

TexelIdCapture::TexelIdCapture(gpu::Context& context, const Scene& scene)
    : context_(context),
      geometry_(context, scene),
      depth_pipeline_(context, object_raster_pipeline("depth_only.frag", true, {})),
      capture_pipeline_(context, object_raster_pipeline("capture.frag", false, {vk::DescriptorType::eCombinedImageSampler})),
      compact_pipeline_(context, "capture_compact.comp",
                        {vk::DescriptorType::eStorageImage, vk::DescriptorType::eStorageBuffer, vk::DescriptorType::eStorageBuffer},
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

gpu::GpuImage TexelIdCapture::upload_texture(const TexelLayout& layout, const std::vector<glm::vec4>& texels) {
  gpu::GpuImage image(context_, gpu::ImageDesc{.format = kColorFormat, .width = layout.width, .height = layout.height,
                                               .mip_levels = layout.levels});
  for (uint32_t m = 0; m < layout.levels; ++m) {
    const auto* begin = texels.data() + layout.level_offset[m];
    image.upload_level(context_, m, 0,
                       std::as_bytes(std::span(begin, size_t{layout.level_width(m)} * layout.level_height(m))));
  }
  return image;
}

void TexelIdCapture::render_depth(const Scene& scene, const glm::mat4& clip_from_world, gpu::RenderTarget& target) {
  context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    target.begin(cmd);
    depth_pipeline_.bind(cmd, gpu::DescriptorWrites(), target.width(), target.height());
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      depth_pipeline_.push_constants(cmd, ObjectPushConstants{clip_from_world * scene.object_to_world(scene.objects[i]),
                                                              glm::vec4(1, 0, 0, 0), glm::vec4(0, 1, 0, 0)});
      geometry_.draw(cmd, i);
    }
    target.end(cmd);
  });
}

void TexelIdCapture::record_object(const vk::raii::CommandBuffer& cmd, const Scene& scene, const glm::mat4& clip_from_world,
                                   const CaptureRequest& request, const gpu::GpuImage& texture, const vk::raii::Sampler& sampler,
                                   gpu::RenderTarget& target, std::optional<vk::Rect2D> area) {
  const glm::mat3x2& m = request.uv_transform;
  const ObjectPushConstants push{clip_from_world * scene.object_to_world(scene.objects[request.object]),
                                 glm::vec4(m[0][0], m[1][0], m[2][0], 0), glm::vec4(m[0][1], m[1][1], m[2][1], 0)};
  target.begin_over_depth(cmd, {0, 0, 0, 0}, area);
  capture_pipeline_.bind(cmd, gpu::DescriptorWrites().sampled_image(0, texture, *sampler), target.width(), target.height());
  if (area) cmd.setScissor(0, *area);
  capture_pipeline_.push_constants(cmd, push);
  geometry_.draw(cmd, request.object);
  target.end(cmd);
}

Image TexelIdCapture::render_textured(const Scene& scene, const Camera& camera, const CaptureRequest& request,
                                      const std::vector<glm::vec4>& texels) {
  const TexelLayout layout = layout_for(request);
  if (texels.size() != layout.texel_count()) throw internal_error("{} texels given, {} expected", texels.size(), layout.texel_count());
  const glm::mat4 clip_from_world =
      scene.projection_matrix(camera, float(request.image_width) / float(request.image_height)) * scene.view_matrix(camera);
  gpu::RenderTarget target(context_, request.image_width, request.image_height, {kColorFormat}, true);
  render_depth(scene, clip_from_world, target);
  const gpu::GpuImage texture = upload_texture(layout, texels);
  const vk::raii::Sampler sampler = gpu::make_sampler(context_, request.filter, request.address_u, request.address_v);
  context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    record_object(cmd, scene, clip_from_world, request, texture, sampler, target, std::nullopt);
  });
  return target.read_rgba(context_, 0);
}

RenderingMatrix TexelIdCapture::capture(const Scene& scene, const Camera& camera, const CaptureRequest& request,
                                        CaptureStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  if (request.object >= scene.objects.size()) throw internal_error("capture of object {} of {}", request.object, scene.objects.size());
  const TexelLayout layout = layout_for(request);
  const uint32_t W = request.image_width, H = request.image_height;
  const glm::mat4 clip_from_world = scene.projection_matrix(camera, float(W) / float(H)) * scene.view_matrix(camera);

  gpu::RenderTarget target(context_, W, H, {kColorFormat}, true);
  render_depth(scene, clip_from_world, target);

  gpu::Buffer entries(context_, size_t{W} * H * sizeof(glm::uvec4), vk::BufferUsageFlagBits::eStorageBuffer, gpu::MemoryUse::Readback);
  gpu::Buffer counters(context_, 2 * sizeof(uint32_t), vk::BufferUsageFlagBits::eStorageBuffer, gpu::MemoryUse::Readback);

  struct Entry {
    uint32_t pixel, column;
    float weight;
  };
  std::vector<Entry> found;
  uint32_t renderings = 0;

  // Runs one probe pass; returns false if two neighbourhoods collided in some footprint.
  // Passes draw and scan only the object's rectangle on screen: a small object's thousands of
  // anisotropic passes would otherwise clear and compact the whole target each time.
  const vk::Rect2D area =
      screen_rectangle(scene.objects[request.object].mesh, clip_from_world * scene.object_to_world(scene.objects[request.object]), W, H);
  const CompactParams compact{W, uint32_t(area.offset.x), uint32_t(area.offset.y), area.extent.width, area.extent.height};
  const vk::raii::Sampler sampler = gpu::make_sampler(context_, request.filter, request.address_u, request.address_v);
  auto run_pass = [&](const ProbeGrid& grid) {
    const gpu::GpuImage texture = upload_texture(layout, probe_texels(layout, grid));
    const uint32_t zero[2] = {0, 0};
    counters.upload(context_, std::as_bytes(std::span(zero)));
    context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
      record_object(cmd, scene, clip_from_world, request, texture, sampler, target, area);
      target.color(0).transition(cmd, vk::ImageLayout::eGeneral);
      compact_pipeline_.bind(cmd, gpu::DescriptorWrites().storage_image(0, target.color(0)).storage_buffer(1, entries).storage_buffer(2, counters));
      compact_pipeline_.push_constants(cmd, compact);
      cmd.dispatch((compact.w + 7) / 8, (compact.h + 7) / 8, 1);
      gpu::barrier_to_host(cmd);
    });
    ++renderings;
    const auto count = counters.download<uint32_t>(context_, 2);
    if (count[1] != 0) return false;
    const auto raw = entries.download<glm::uvec4>(context_, count[0]);
    for (const glm::uvec4& e : raw) {
      float w;
      std::memcpy(&w, &e.z, sizeof w);
      found.push_back({e.x, e.y, w});
    }
    return true;
  };

  const bool wrap_x = request.address_u == gpu::AddressMode::Repeat, wrap_y = request.address_v == gpu::AddressMode::Repeat;
  // A spacing that is enough along a clamped axis, made cyclic along a repeating one.
  auto spacing_x = [&](uint32_t s) { return wrap_x ? wrapping_spacing(s, layout, true) : s; };
  auto spacing_y = [&](uint32_t s) { return wrap_y ? wrapping_spacing(s, layout, false) : s; };
  ProbeGrid base{};
  switch (request.filter) {
    case FilterMode::Nearest:
    case FilterMode::Bilinear: base = {spacing_x(3), spacing_y(3), 0, 0, 1, 0}; break;
    case FilterMode::Trilinear: base = {spacing_x(6), spacing_y(6), 0, 0, 3, 0}; break;
    case FilterMode::Anisotropic: {
      // The footprint's spread per axis, measured by rendering texel coordinates and squares;
      // along a repeating axis also with the coordinates shifted half a level, keeping per pixel
      // the smaller variance (only a footprint across the seam differs, and then only the shifted
      // one is right).
      const Image moments = render_textured(scene, camera, request, moment_texels(layout));
      ++renderings;
      std::optional<Image> shifted;
      if (wrap_x || wrap_y) {
        shifted = render_textured(scene, camera, request, moment_texels(layout, wrap_x, wrap_y));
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
      base = {spacing_x(spacing(spread_x)), spacing_y(spacing(spread_y)), 0, 0, 1, 0};
      break;
    }
  }
  base.wrap_x = wrap_x;
  base.wrap_y = wrap_y;

  for (;;) {
    found.clear();
    bool clean = true;
    for (uint32_t phase = 0; phase < base.level_spacing && clean; ++phase)
      for (uint32_t oy = 0; oy < base.sy && clean; ++oy)
        for (uint32_t ox = 0; ox < base.sx && clean; ++ox)
          clean = run_pass({base.sx, base.sy, ox, oy, base.level_spacing, phase, wrap_x, wrap_y});
    if (clean) break;
    if (request.filter != FilterMode::Anisotropic)
      throw internal_error("probe neighbourhoods collided under {} filtering", gpu::to_string(request.filter));
    // The measured spread underestimated the filter's support: widen the grid and start over.
    base.sx = spacing_x(base.sx * 2);
    base.sy = spacing_y(base.sy * 2);
    log::debug("anisotropic capture: widening probe spacing to {}x{}", base.sx, base.sy);
  }

  // Deterministic order whatever the device's atomics did: by pixel, then column.
  std::sort(found.begin(), found.end(),
            [](const Entry& a, const Entry& b) { return a.pixel != b.pixel ? a.pixel < b.pixel : a.column < b.column; });
  RenderingMatrix A;
  A.image_width = W;
  A.image_height = H;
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

  if (stats) {
    stats->renderings = renderings;
    stats->spacing_x = base.sx;
    stats->spacing_y = base.sy;
    stats->level_spacing = base.level_spacing;
    stats->seconds = seconds_since(start);
  }
  return A;
}

}  // namespace rayfold
