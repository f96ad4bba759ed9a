#include "engine/infer/environment_capture.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/matrix.hpp>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/core/thread_pool.h"
#include "engine/core/timing.h"
#include "engine/gpu/buffer.h"
#include "engine/gpu/sampler.h"
#include "engine/image/cube_map.h"
#include "engine/infer/probe_passes.h"

namespace rayfold {
namespace {

// Probes every 6th texel of every 3rd level, as trilinear texture capture does: a trilinear
// footprint reaches 2.5 texels of the probed level (its coarser level's taps).
constexpr uint32_t kSpacing = 6, kLevelSpacing = 3;
// How far, in the probed level's texels, a probe's neighbourhood continues onto the faces
// across its face's edges: past the 2.5 a footprint reaches.
constexpr double kSeamReach = 3.0;
// Texels in no probe's neighbourhood name this (in the split encoding, halves of 65535), so a
// footprint mixing them with a neighbourhood fails its check.
constexpr uint32_t kNoProbe = 0xFFFFFFFFu;

// One pass: a grid of spacing `spacing` at offset (ox, oy) on face `face`, on the levels
// ≡ phase (mod kLevelSpacing).
struct CubeProbeGrid {
  uint32_t spacing, ox, oy, phase, face;
};

std::vector<CubeProbeGrid> cube_passes(uint32_t spacing) {
  std::vector<CubeProbeGrid> passes;
  for (uint32_t phase = 0; phase < kLevelSpacing; ++phase)
    for (uint32_t face = 0; face < kCubeFaces; ++face)
      for (uint32_t oy = 0; oy < spacing; ++oy)
        for (uint32_t ox = 0; ox < spacing; ++ox) passes.push_back({spacing, ox, oy, phase, face});
  return passes;
}

// The grid coordinate nearest t along an axis of `size` texels, clamped to the grid; −1 where the
// grid has no point on it.
int nearest_grid(double t, uint32_t spacing, uint32_t offset, uint32_t size) {
  if (offset >= size) return -1;
  const double last = std::floor(double(size - 1 - offset) / spacing);
  return int(offset + spacing * std::clamp(std::round((t - offset) / spacing), 0.0, last));
}

glm::vec4 split_texel(uint32_t id, bool probe) {
  return {probe ? 1.0f : 0.0f, float(id & 0xFFFFu), float(id >> 16), float(check_code(id))};
}

// The probe cube map of one pass, every level and face in TexelLayout order. A texel belongs to
// the neighbourhood of the nearest grid point on the probed face, in that face's plane: its own
// coordinates there, or for a texel of an adjacent face within kSeamReach of the shared edge, its
// place once that face is unfolded about the edge into the probed face's plane. That is where the
// sampler's seamless filtering puts it too, so a footprint across the edge reads one name.
void write_cube_probes(const TexelLayout& layout, const CubeProbeGrid& grid, std::span<glm::vec4> texels,
                       ThreadPool& pool) {
  const glm::vec4 none = split_texel(kNoProbe, false);
  const glm::dvec3 probed_normal = cube_face_normal(grid.face);
  for (uint32_t m = 0; m < layout.levels; ++m) {
    // The probed level whose neighbourhoods this level's texels belong to (trilinear mixes a
    // probed level with one neighbour), as for textures.
    const uint32_t r = (m + kLevelSpacing - grid.phase) % kLevelSpacing;
    const int l = r == 0 ? int(m) : r == 1 ? int(m) - 1 : r == kLevelSpacing - 1 ? int(m) + 1 : -1;
    const uint32_t size = layout.level_width(m);
    if (l < 0 || l >= int(layout.levels)) {
      std::fill_n(texels.begin() + layout.level_offset[m], size_t{6} * size * size, none);
      continue;
    }
    const uint32_t probed_size = layout.level_width(uint32_t(l));
    pool.parallel_for(0, 6, [&](size_t f) {
      const auto face = uint32_t(f);
      const bool opposite = face != grid.face && face / 2 == grid.face / 2;
      const glm::dvec3 normal = cube_face_normal(face);
      for (uint32_t y = 0; y < size; ++y)
        for (uint32_t x = 0; x < size; ++x) {
          glm::vec4& out = texels[layout.column(m, x, y, face)];
          out = none;
          if (opposite) continue;
          const double a = (x + 0.5) / size * 2.0 - 1.0, b = (y + 0.5) / size * 2.0 - 1.0;
          glm::dvec2 c(a, b);
          if (face != grid.face) {
            const glm::dvec3 p = cube_face_point(face, a, b);
            const double beyond = 1.0 - glm::dot(p, probed_normal);  // in face units, 2 to a face
            if (beyond * 0.5 * probed_size > kSeamReach) continue;
            c = cube_face_coordinates(grid.face, p + beyond * (probed_normal + normal));
          }
          const double tx = (c.x + 1.0) * 0.5 * probed_size - 0.5, ty = (c.y + 1.0) * 0.5 * probed_size - 0.5;
          const int gx = nearest_grid(tx, grid.spacing, grid.ox, probed_size);
          const int gy = nearest_grid(ty, grid.spacing, grid.oy, probed_size);
          if (gx < 0 || gy < 0) continue;
          const bool probe = int(m) == l && face == grid.face && int(x) == gx && int(y) == gy;
          out = split_texel(layout.column(uint32_t(l), uint32_t(gx), uint32_t(gy), grid.face), probe);
        }
    });
  }
}

glm::mat4 clip_from_world(const Scene& scene, const Camera& camera, const EnvironmentCaptureRequest& request) {
  return scene.projection_matrix(camera, float(request.image_width) / float(request.image_height)) *
         scene.view_matrix(camera);
}

// The request's uniforms, in a buffer the passes read.
gpu::Buffer texgen_buffer(gpu::Context& context, const Scene& scene, const Camera& camera,
                          const EnvironmentCaptureRequest& request) {
  const glm::vec3 eye(glm::inverse(scene.view_matrix(camera))[3]);
  const gpu::EnvironmentTexgen texgen = gpu::environment_texgen(scene.object_to_world(scene.objects[request.object]),
                                                                eye, request.impostor, request.lod_bias);
  gpu::Buffer buffer(context, sizeof texgen, vk::BufferUsageFlagBits::eUniformBuffer, gpu::MemoryUse::Upload);
  buffer.upload(context, std::as_bytes(std::span(&texgen, 1)));
  return buffer;
}

TexelLayout layout_for(const Scene& scene, const EnvironmentCaptureRequest& request) {
  if (request.object >= scene.objects.size())
    throw internal_error("environment capture of object {} of {}", request.object, scene.objects.size());
  if (!std::has_single_bit(request.face_size))
    throw internal_error("cube map faces of {} texels: a power of two is needed", request.face_size);
  return TexelLayout::cube_chain(request.face_size);
}

}  // namespace

EnvironmentCapture::EnvironmentCapture(gpu::Context& context, const Scene& scene)
    : context_(context), raster_(context, scene), compact_pipeline_(make_compact_pipeline(context)) {}

Image EnvironmentCapture::render(const Scene& scene, const Camera& camera, const EnvironmentCaptureRequest& request,
                                 std::span<const glm::vec4> texels) {
  const TexelLayout layout = layout_for(scene, request);
  if (texels.size() != layout.texel_count())
    throw internal_error("{} cube texels given, {} expected", texels.size(), layout.texel_count());
  const glm::mat4 clip = clip_from_world(scene, camera, request);
  const gpu::GpuImage map = gpu::upload_cube_map(context_, layout.width, layout.levels, texels);
  const vk::raii::Sampler sampler = gpu::make_sampler(context_, gpu::FilterMode::Trilinear);
  const gpu::Buffer texgen = texgen_buffer(context_, scene, camera, request);
  gpu::RenderTarget target(context_, request.image_width, request.image_height, {gpu::kObjectRasterFormat}, true);
  raster_.render_depth(scene, clip, target);
  context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    raster_.record_environment_mapped(cmd, scene, clip, request.object, texgen, map, sampler, target);
  });
  return target.read_rgba(context_, 0);
}

RenderingMatrix EnvironmentCapture::capture(const Scene& scene, const Camera& camera,
                                            const EnvironmentCaptureRequest& request, EnvironmentCaptureStats* stats) {
  const auto start = Clock::now();
  const TexelLayout layout = layout_for(scene, request);
  const uint32_t W = request.image_width, H = request.image_height;
  const glm::mat4 clip = clip_from_world(scene, camera, request);
  gpu::RenderTarget target(context_, W, H, {gpu::kObjectRasterFormat}, true);
  raster_.render_depth(scene, clip, target);
  const vk::raii::Sampler sampler = gpu::make_sampler(context_, gpu::FilterMode::Trilinear);
  const gpu::Buffer texgen = texgen_buffer(context_, scene, camera, request);
  const Object& object = scene.objects[request.object];
  ProbePasses passes(context_, compact_pipeline_, layout, target,
                     screen_rectangle(object.mesh, clip * scene.object_to_world(object), W, H), 1,
                     [&](const vk::raii::CommandBuffer& cmd, const gpu::GpuImage& map, std::optional<vk::Rect2D> area) {
                       raster_.record_environment_mapped(cmd, scene, clip, request.object, texgen, map, sampler, target,
                                                         area);
                     });
  ThreadPool pool;
  EnvironmentCaptureStats run;
  std::vector<CaptureEntry> found;
  std::vector<uint32_t> pixels = passes.object_pixels();
  for (uint32_t spacing = kSpacing; !pixels.empty(); spacing *= 2) {
    if (spacing > 2 * layout.width)
      throw internal_error("environment capture: {} pixels mix probes spaced past the face size", pixels.size());
    passes.select(pixels);
    const size_t first_new = found.size();
    const std::vector<CubeProbeGrid> grids = cube_passes(spacing);
    passes.run(
        grids.size(), ProbeEncoding::Split, 1,
        [&](size_t pass, std::span<glm::vec4> texels) { write_cube_probes(layout, grids[pass], texels, pool); },
        [](size_t, uint32_t id) { return id; }, found);
    run.renderings += uint32_t(grids.size());
    ++run.rounds;
    std::vector<uint32_t> conflicted = passes.conflicted();
    // Their rows from this round are incomplete: dropped, and captured again spaced wider.
    found.erase(std::remove_if(found.begin() + std::ptrdiff_t(first_new), found.end(),
                               [&](const CaptureEntry& e) {
                                 return std::binary_search(conflicted.begin(), conflicted.end(), e.pixel);
                               }),
                found.end());
    if (run.rounds > 1) run.recaptured_pixels += uint32_t(pixels.size());
    log::debug("environment capture round {}: {} pixels, {} passes at spacing {}{}", run.rounds, pixels.size(),
               grids.size(), spacing,
               conflicted.empty() ? "" : fmt::format("; {} footprints reach past it", conflicted.size()));
    pixels = std::move(conflicted);
  }
  RenderingMatrix A = compact_rows(std::move(found), layout, W, H);
  run.seconds = seconds_since(start);
  if (stats) *stats = run;
  return A;
}

}  // namespace rayfold
