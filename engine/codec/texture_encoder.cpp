#include "engine/codec/texture_encoder.h"

#include <chrono>
#include <cmath>
#include <limits>

#include "engine/codec/laplacian_pyramid.h"
#include "engine/codec/level_codec.h"
#include "engine/core/error.h"
#include "engine/core/thread_pool.h"
#include "engine/image/color.h"

namespace rayfold::codec {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

size_t leaf_count(const BlockSource& s) {
  size_t n = 1;
  for (uint32_t c : s.count) n *= c;
  return n;
}

// The leaves of one unit (block, layer) in the coded domain: x^(1/γ), negatives (solver
// undershoot) clamped to black first.
std::vector<LevelImage> coded_leaves(const LeafLoader& load, const BlockSource& source, size_t block, Layer layer,
                                     float gamma) {
  std::vector<LevelImage> leaves = load(block, layer);
  if (leaves.size() != leaf_count(source))
    throw internal_error("block {} layer {}: {} textures for {} samples", block, to_string(layer), leaves.size(), leaf_count(source));
  for (LevelImage& leaf : leaves) {
    if (leaf.width != source.chart.width || leaf.height != source.chart.height)
      throw internal_error("block {}: a {}x{} texture for a {}x{} chart", block, leaf.width, leaf.height, source.chart.width,
                           source.chart.height);
    for (float& v : leaf.rgb) v = gamma_encode(std::max(v, 0.0f), gamma);
  }
  return leaves;
}

// Energy of an image: its MSE when dropped (coded as zero).
double energy(const LevelImage& image) {
  double sum = 0;
  for (float v : image.rgb) sum += double(v) * v;
  return image.rgb.empty() ? 0.0 : sum / double(image.rgb.size());
}

struct Unit {
  size_t block = 0;
  Layer layer = Layer::Diffuse;
};

}  // namespace

EncodedTextures encode_textures(std::span<const BlockSource> sources, std::span<const double> object_area,
                                const LeafLoader& load, const EncodeSettings& settings) {
  EncodedTextures out;
  std::vector<Unit> units;
  std::vector<size_t> object_leaves(object_area.size(), 0);
  for (size_t b = 0; b < sources.size(); ++b) {
    if (sources[b].object >= object_area.size()) throw internal_error("block {} of object {} with {} objects", b, sources[b].object, object_area.size());
    object_leaves[sources[b].object] += leaf_count(sources[b]);
    for (int l = 0; l < kLayerCount; ++l) units.push_back({b, Layer(l)});
  }
  const std::vector<double> ladder = quality_ladder(settings.codec);
  ThreadPool pool(settings.threads);

  // Pass 1: schedules and the rate–distortion curve of every level image.
  struct Measured {
    std::vector<Shift> schedule;
    std::vector<std::vector<AllocationItem>> items;  // per level, per cell
  };
  std::vector<Measured> measured(units.size());
  auto start = Clock::now();
  pool.parallel_for(0, units.size(), [&](size_t u) {
    const BlockSource& source = sources[units[u].block];
    const std::vector<LevelImage> leaves = coded_leaves(load, source, units[u].block, units[u].layer, settings.gamma);
    Measured& m = measured[u];
    m.schedule = settings.adaptive ? adaptive_schedule(leaves, source.count,
                                                       [&](const LevelImage& image) {
                                                         return estimate_dct_bytes(image, settings.search_quality);
                                                       })
                                   : uniform_schedule(source.count);
    const LaplacianPyramid pyramid = LaplacianPyramid::build(leaves, source.count, m.schedule);
    m.items.resize(pyramid.level_count());
    for (size_t k = 0; k < pyramid.level_count(); ++k)
      for (uint32_t c = 0; c < pyramid.level(k).size(); ++c) {
        const LevelImage& image = pyramid.level(k)[c];
        AllocationItem item;
        item.group = source.object;
        item.share = double(pyramid.leaves_of(k, c)) / double(object_leaves[source.object]);
        item.curve.push_back({-std::numeric_limits<double>::infinity(), 0, energy(image)});
        for (const RatePoint& p : rate_distortion_curve(image, settings.codec, ladder)) item.curve.push_back(p);
        m.items[k].push_back(std::move(item));
      }
  });
  out.measure_seconds = seconds_since(start);

  // The content's structure: blocks, pyramids and the image table, in unit order.
  std::vector<AllocationItem> items;
  out.blocks.resize(sources.size());
  for (size_t b = 0; b < sources.size(); ++b) {
    out.blocks[b].object = sources[b].object;
    out.blocks[b].first = sources[b].first;
    out.blocks[b].count = sources[b].count;
    out.blocks[b].chart = sources[b].chart;
  }
  for (size_t u = 0; u < units.size(); ++u) {
    LayerPyramid& pyramid = out.blocks[units[u].block].layers[size_t(units[u].layer)];
    for (size_t k = 0; k < measured[u].schedule.size(); ++k) {
      pyramid.levels.push_back({measured[u].schedule[k], static_cast<uint32_t>(out.images.size())});
      for (AllocationItem& item : measured[u].items[k]) {
        out.images.push_back({settings.codec, sources[units[u].block].chart.width, sources[units[u].block].chart.height,
                              static_cast<uint32_t>(units[u].block), units[u].layer, static_cast<uint32_t>(k)});
        items.push_back(std::move(item));
      }
    }
  }

  start = Clock::now();
  AllocationSettings allocation;
  allocation.budget_bytes = settings.budget_bytes;
  allocation.group_area.assign(object_area.begin(), object_area.end());
  allocation.alpha = settings.alpha;
  out.allocation = allocate_storage(items, allocation);
  out.object_mse = out.allocation.group_mse;
  out.allocate_seconds = seconds_since(start);

  // Pass 2: the same pyramids again, each image coded at its chosen point.
  start = Clock::now();
  out.streams.resize(out.images.size());
  pool.parallel_for(0, units.size(), [&](size_t u) {
    const BlockSource& source = sources[units[u].block];
    const LayerPyramid& layer = out.blocks[units[u].block].layers[size_t(units[u].layer)];
    const std::vector<LevelImage> leaves = coded_leaves(load, source, units[u].block, units[u].layer, settings.gamma);
    const LaplacianPyramid pyramid = LaplacianPyramid::build(leaves, source.count, measured[u].schedule);
    for (size_t k = 0; k < pyramid.level_count(); ++k)
      for (uint32_t c = 0; c < pyramid.level(k).size(); ++c) {
        const size_t i = layer.levels[k].first_image + c;
        const RatePoint& point = items[i].curve[out.allocation.choice[i]];
        if (point.bytes == 0) continue;  // dropped: decoders add nothing
        out.streams[i] = encode_level(pyramid.level(k)[c], settings.codec, point.quality);
        if (out.streams[i].size() != point.bytes)
          throw internal_error("level image {} coded to {} bytes, {} when measured", i, out.streams[i].size(), point.bytes);
      }
  });
  out.code_seconds = seconds_since(start);
  return out;
}

}  // namespace rayfold::codec
