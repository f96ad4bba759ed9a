#include "engine/infer/probe_passes.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "engine/core/error.h"
#include "engine/core/timing.h"
#include "shaders/constants.h"  // generated from shaders/include/*.glsl

namespace rayfold {

static_assert(uint32_t(ProbeEncoding::Split) == glsl::capture_compact::kEncodingSplit &&
              uint32_t(ProbeEncoding::Clustered) == glsl::capture_compact::kEncodingClustered &&
              uint32_t(ProbeEncoding::Paired) == glsl::capture_compact::kEncodingPaired);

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

gpu::ComputePipeline make_compact_pipeline(gpu::Context& context) {
  return gpu::ComputePipeline(context, "capture_compact.comp",
                              {vk::DescriptorType::eStorageImage, vk::DescriptorType::eStorageBuffer,
                               vk::DescriptorType::eStorageBuffer, vk::DescriptorType::eStorageBuffer,
                               vk::DescriptorType::eStorageBuffer},
                              sizeof(CompactParams));
}

ProbePasses::ProbePasses(gpu::Context& context, const gpu::ComputePipeline& compact_pipeline, const TexelLayout& layout,
                         gpu::RenderTarget& target, vk::Rect2D object_area, uint32_t probes_per_cell, ProbeDraw draw)
    : context_(context),
      compact_pipeline_(compact_pipeline),
      texel_count_(layout.texel_count()),
      target_(target),
      draw_(std::move(draw)),
      pixel_count_(uint32_t(target.width()) * target.height()),
      entries_per_pixel_(probes_per_cell),
      capacity_(pixel_count_ * entries_per_pixel_),
      entries_(context, size_t{capacity_} * sizeof(glm::uvec4), vk::BufferUsageFlagBits::eStorageBuffer,
               gpu::MemoryUse::Readback),
      counters_(context, 2 * sizeof(uint32_t), vk::BufferUsageFlagBits::eStorageBuffer, gpu::MemoryUse::Readback),
      selected_(context, size_t{pixel_count_} * sizeof(uint32_t), vk::BufferUsageFlagBits::eStorageBuffer,
                gpu::MemoryUse::Upload),
      conflicted_(context, size_t{pixel_count_} * sizeof(uint32_t), vk::BufferUsageFlagBits::eStorageBuffer,
                  gpu::MemoryUse::Readback),
      texture_(context,
               gpu::ImageDesc{.format = gpu::kObjectRasterFormat,
                              .width = layout.width,
                              .height = layout.height,
                              .mip_levels = layout.levels,
                              .cube = layout.faces == 6,
                              .usage = vk::ImageUsageFlagBits::eSampled | vk::ImageUsageFlagBits::eTransferDst}),
      chain_bytes_(texture_.level_chain_bytes()),
      slots_(uint32_t(std::clamp<size_t>(kStagingBudget / chain_bytes_, 1, kMaxBatch))),
      staging_(context, chain_bytes_ * slots_, vk::BufferUsageFlagBits::eTransferSrc, gpu::MemoryUse::Upload),
      prepass_depth_(context, gpu::ImageDesc{.format = target.depth().desc().format,
                                             .width = target.width(),
                                             .height = target.height(),
                                             .usage = vk::ImageUsageFlagBits::eSampled}),
      object_area_(object_area) {
  if (!staging_.host_visible() || chain_bytes_ != size_t{texel_count_} * sizeof(glm::vec4))
    throw internal_error("capture: probe staging is not mapped, or a chain is not {} RGBA32F texels", texel_count_);
  context.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    const vk::Rect2D whole{{0, 0}, {target.width(), target.height()}};
    copy_depth(cmd, target_.depth(), prepass_depth_, std::span(&whole, 1));
  });
}

void ProbePasses::select(std::span<const uint32_t> pixels, uint32_t covered) {
  std::vector<uint32_t> mask(pixel_count_, 0u);
  uint32_t x0 = target_.width(), y0 = target_.height(), x1 = 0, y1 = 0;
  for (uint32_t p : pixels) {
    mask[p] = 1u;
    const uint32_t x = p % target_.width(), y = p / target_.width();
    x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x + 1), y1 = std::max(y1, y + 1);
  }
  selected_.upload(context_, std::span<const uint32_t>(mask));
  std::fill(mask.begin(), mask.end(), 0u);
  conflicted_.upload(context_, std::span<const uint32_t>(mask));
  selected_count_ = uint32_t(pixels.size());
  conflicts_ = 0;
  if (pixels.empty()) return;
  // Drawn two pixels wider than the selection, clamped to the object's rectangle, so every
  // selected pixel's 2×2 quad (its derivatives, hence its footprint) is shaded as before.
  const int32_t ax0 = object_area_.offset.x, ay0 = object_area_.offset.y;
  const int32_t ax1 = ax0 + int32_t(object_area_.extent.width), ay1 = ay0 + int32_t(object_area_.extent.height);
  const int32_t rx0 = std::max(ax0, int32_t(x0) - 2), ry0 = std::max(ay0, int32_t(y0) - 2);
  const int32_t rx1 = std::min(ax1, int32_t(x1) + 2), ry1 = std::min(ay1, int32_t(y1) + 2);
  area_ = vk::Rect2D{{rx0, ry0}, {uint32_t(rx1 - rx0), uint32_t(ry1 - ry0)}};
  mask_depth(pixels, covered);
  compact_ = {target_.width(), uint32_t(rx0), uint32_t(ry0), area_.extent.width, area_.extent.height, capacity_, 0, 0};
}

void ProbePasses::run(size_t passes, ProbeEncoding encoding, uint32_t probes,
                      const std::function<void(size_t, std::span<glm::vec4>)>& write,
                      const std::function<uint32_t(size_t, uint32_t)>& column, std::vector<CaptureEntry>& found) {
  if (selected_count_ == 0 || passes == 0) return;
  if (probes > entries_per_pixel_)
    throw internal_error("capture: {} probes a cell, the entry buffer holds {} a pixel", probes, entries_per_pixel_);
  compact_.encoding = uint32_t(encoding);
  const size_t batch = std::clamp<size_t>(capacity_ / (size_t{selected_count_} * entries_per_pixel_), 1, slots_);
  for (size_t first = 0; first < passes; first += batch) {
    const size_t count = std::min(batch, passes - first);
    auto start = Clock::now();
    // Written straight into the mapped staging memory: one pass over each chain, not a write
    // and then a copy of it.
    for (size_t k = 0; k < count; ++k)
      write(first + k,
            std::span(reinterpret_cast<glm::vec4*>(staging_.mapped() + k * chain_bytes_), size_t{texel_count_}));
    staging_.flush();
    seconds_.probes += seconds_since(start);
    start = Clock::now();
    const uint32_t zero[2] = {0, 0};
    counters_.upload(context_, std::as_bytes(std::span(zero)));
    context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
      for (size_t k = 0; k < count; ++k) {
        // The transition into the copy waits for the previous pass's drawing to stop sampling.
        texture_.record_upload_levels(cmd, staging_.handle(), k * chain_bytes_);
        draw_(cmd, texture_, area_);
        target_.color(0).transition(cmd, vk::ImageLayout::eGeneral);
        compact_pipeline_.bind(cmd, gpu::DescriptorWrites()
                                        .storage_image(0, target_.color(0))
                                        .storage_buffer(1, entries_)
                                        .storage_buffer(2, counters_)
                                        .storage_buffer(3, selected_)
                                        .storage_buffer(4, conflicted_));
        compact_.pass = uint32_t(k);
        compact_pipeline_.push_constants(cmd, compact_);
        constexpr uint32_t group = glsl::capture_compact::kGroupSize;
        cmd.dispatch((compact_.w + group - 1) / group, (compact_.h + group - 1) / group, 1);
        gpu::barrier_all(cmd);
      }
      gpu::barrier_to_host(cmd);
    });
    seconds_.device += seconds_since(start);
    start = Clock::now();
    const auto counts = counters_.download<uint32_t>(context_, 2);
    if (counts[0] > capacity_)
      throw internal_error("capture: {} entries from {} passes overflow the {} the buffer holds", counts[0], count,
                           capacity_);
    conflicts_ += counts[1];
    const auto raw = entries_.download<glm::uvec4>(context_, counts[0]);
    for (const glm::uvec4& e : raw) {
      float w;
      std::memcpy(&w, &e.z, sizeof w);
      found.push_back({e.x, column(first + e.w, e.y), w});
    }
    seconds_.readback += seconds_since(start);
  }
}

void ProbePasses::copy_depth(const vk::raii::CommandBuffer& cmd, gpu::GpuImage& from, gpu::GpuImage& to,
                             std::span<const vk::Rect2D> rects) {
  from.transition(cmd, vk::ImageLayout::eTransferSrcOptimal);
  to.transition(cmd, vk::ImageLayout::eTransferDstOptimal);
  std::vector<vk::ImageCopy> regions;
  regions.reserve(rects.size());
  const vk::ImageSubresourceLayers depth{vk::ImageAspectFlagBits::eDepth, 0, 0, 1};
  for (const vk::Rect2D& r : rects)
    regions.push_back({.srcSubresource = depth,
                       .srcOffset = {r.offset.x, r.offset.y, 0},
                       .dstSubresource = depth,
                       .dstOffset = {r.offset.x, r.offset.y, 0},
                       .extent = {r.extent.width, r.extent.height, 1}});
  cmd.copyImage(from.handle(), vk::ImageLayout::eTransferSrcOptimal, to.handle(), vk::ImageLayout::eTransferDstOptimal,
                regions);
}

void ProbePasses::mask_depth(std::span<const uint32_t> pixels, uint32_t covered) {
  const uint32_t width = target_.width(), height = target_.height(), quads_x = (width + 1) / 2;
  std::vector<uint32_t> quads;
  quads.reserve(pixels.size());
  for (uint32_t p : pixels) quads.push_back((p / width / 2) * quads_x + (p % width) / 2);
  std::sort(quads.begin(), quads.end());
  quads.erase(std::unique(quads.begin(), quads.end()), quads.end());
  const bool sparse = 4 * uint64_t(quads.size()) * 2 <= uint64_t{area_.extent.width} * area_.extent.height ||
                      4 * uint64_t(quads.size()) * 4 <= 3 * uint64_t{covered};
  if (!sparse && !masked_) return;
  std::vector<vk::Rect2D> runs;
  if (!sparse) {
    runs.push_back({{0, 0}, {width, height}});
  } else {
    // Quads side by side in a row of quads, one copy region each run.
    for (size_t i = 0; i < quads.size();) {
      size_t j = i + 1;
      while (j < quads.size() && quads[j] == quads[j - 1] + 1 && quads[j] % quads_x != 0) ++j;
      const uint32_t x = (quads[i] % quads_x) * 2, y = (quads[i] / quads_x) * 2;
      runs.push_back({{int32_t(x), int32_t(y)}, {std::min(uint32_t(j - i) * 2, width - x), std::min(2u, height - y)}});
      i = j;
    }
  }
  context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    gpu::GpuImage& depth = target_.depth();
    if (sparse) {
      depth.transition(cmd, vk::ImageLayout::eTransferDstOptimal);
      cmd.clearDepthStencilImage(depth.handle(), vk::ImageLayout::eTransferDstOptimal,
                                 vk::ClearDepthStencilValue{0.0f, 0},
                                 vk::ImageSubresourceRange{vk::ImageAspectFlagBits::eDepth, 0, 1, 0, 1});
    }
    copy_depth(cmd, prepass_depth_, depth, runs);
  });
  masked_ = sparse;
}

RenderingMatrix compact_rows(std::vector<CaptureEntry> entries, const TexelLayout& layout, uint32_t width,
                             uint32_t height) {
  // Bucketed by pixel (a counting sort: millions of entries over a target's pixels), then each
  // pixel's few entries by column.
  std::vector<uint32_t> first(size_t{width} * height + 1, 0);
  for (const CaptureEntry& e : entries) ++first[e.pixel + 1];
  for (size_t p = 1; p < first.size(); ++p) first[p] += first[p - 1];
  std::vector<CaptureEntry> found(entries.size());
  {
    std::vector<uint32_t> next(first.begin(), first.end() - 1);
    for (const CaptureEntry& e : entries) found[next[e.pixel]++] = e;
    std::vector<CaptureEntry>().swap(entries);
  }
  for (size_t p = 0; p + 1 < first.size(); ++p)
    if (first[p + 1] - first[p] > 1)
      std::sort(found.begin() + first[p], found.begin() + first[p + 1],
                [](const CaptureEntry& a, const CaptureEntry& b) { return a.column < b.column; });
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

}  // namespace rayfold
