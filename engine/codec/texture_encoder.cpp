#include "engine/codec/texture_encoder.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "engine/codec/laplacian_pyramid.h"
#include "engine/codec/level_codec.h"
#include "engine/core/error.h"
#include "engine/core/thread_pool.h"
#include "engine/core/timing.h"
#include "engine/image/color.h"

namespace rayfold::codec {
namespace {

size_t leaf_count(const BlockSource& s) {
  size_t n = 1;
  for (uint32_t c : s.count) n *= c;
  return n;
}

std::vector<bool> seen_leaves(const BlockSource& s) {
  std::vector<bool> seen(leaf_count(s), true);
  for (uint32_t leaf : s.unseen) {
    if (leaf >= seen.size()) throw internal_error("unseen leaf {} of a block of {} samples", leaf, seen.size());
    seen[leaf] = false;
  }
  return seen;
}

std::vector<uint32_t> leaf_index(size_t leaf, std::span<const uint32_t> count) {
  std::vector<uint32_t> index(count.size());
  for (size_t d = 0; d < count.size(); ++d) {
    index[d] = uint32_t(leaf % count[d]);
    leaf /= count[d];
  }
  return index;
}

// The seen leaf nearest to `leaf` in the block's sample grid (L1 distance, then the lower index).
size_t nearest_seen(size_t leaf, std::span<const uint32_t> count, const std::vector<bool>& seen) {
  const std::vector<uint32_t> at = leaf_index(leaf, count);
  size_t best = seen.size();
  int64_t best_distance = INT64_MAX;
  for (size_t other = 0; other < seen.size(); ++other) {
    if (!seen[other]) continue;
    const std::vector<uint32_t> there = leaf_index(other, count);
    int64_t distance = 0;
    for (size_t d = 0; d < count.size(); ++d) distance += std::abs(int64_t(at[d]) - int64_t(there[d]));
    if (distance < best_distance) best_distance = distance, best = other;
  }
  return best;
}

// The leaves of one unit (block, layer) in the coded domain: x^(1/γ), negatives (solver
// undershoot) clamped to black first; cube atlases as they come (signed, and coded already). An unseen leaf takes its
// nearest seen leaf's texture, so the pyramid's coarser levels stay those of the seen samples and its detail there is
// small.
std::vector<LevelImage> coded_leaves(const LeafLoader& load, const BlockSource& source, size_t block, Layer layer,
                                     float gamma) {
  std::vector<LevelImage> leaves = load(block, layer);
  if (leaves.size() != leaf_count(source))
    throw internal_error("block {} layer {}: {} textures for {} samples", block, to_string(layer), leaves.size(),
                         leaf_count(source));
  const std::vector<bool> seen = seen_leaves(source);
  for (size_t i = 0; i < leaves.size(); ++i) {
    LevelImage& leaf = leaves[i];
    if (!seen[i]) continue;
    if (leaf.width != source.chart.width || leaf.height != source.chart.height)
      throw internal_error("block {}: a {}x{} texture for a {}x{} chart", block, leaf.width, leaf.height,
                           source.chart.width, source.chart.height);
    if (!is_environment(layer))
      for (float& v : leaf.rgb) v = gamma_encode(std::max(v, 0.0f), gamma);
  }
  for (size_t i = 0; i < leaves.size(); ++i)
    if (!seen[i]) leaves[i] = leaves[nearest_seen(i, source.count, seen)];
  return leaves;
}

// Per dimension: whether every leaf equals, bit for bit, its neighbour along it.
std::vector<bool> constant_dimensions(std::span<const LevelImage> leaves, std::span<const uint32_t> count) {
  std::vector<bool> constant(count.size());
  size_t stride = 1;
  for (size_t d = 0; d < count.size(); ++d) {
    constant[d] = count[d] > 1;
    for (size_t leaf = 0; leaf < leaves.size() && constant[d]; ++leaf)
      if ((leaf / stride) % count[d] != 0) constant[d] = leaves[leaf].rgb == leaves[leaf - stride].rgb;
    stride *= count[d];
  }
  return constant;
}

// The leaves at index 0 along the `dropped` dimensions, in block order over the others.
std::vector<LevelImage> leaves_at_first_index(std::span<const LevelImage> leaves, std::span<const uint32_t> count,
                                              const std::vector<bool>& dropped) {
  std::vector<LevelImage> kept;
  for (size_t leaf = 0; leaf < leaves.size(); ++leaf) {
    bool first = true;
    size_t rest = leaf;
    for (size_t d = 0; d < count.size(); ++d) {
      first &= !dropped[d] || rest % count[d] == 0;
      rest /= count[d];
    }
    if (first) kept.push_back(leaves[leaf]);
  }
  return kept;
}

// How many seen leaves each cell of level k adds to.
std::vector<uint32_t> seen_per_cell(const BlockSource& source, const LaplacianPyramid& pyramid, size_t k) {
  const std::vector<bool> seen = seen_leaves(source);
  std::vector<uint32_t> cells(pyramid.level(k).size(), 0);
  for (size_t leaf = 0; leaf < seen.size(); ++leaf)
    if (seen[leaf]) ++cells[level_cell(source.count, pyramid.schedule()[k], leaf_index(leaf, source.count))];
  return cells;
}

// Energy of an image: its MSE when dropped (coded as zero).
double energy(const LevelImage& image) {
  double sum = 0;
  for (float v : image.rgb) sum += double(v) * v;
  return image.rgb.empty() ? 0.0 : sum / double(image.rgb.size());
}

}  // namespace

TextureEncoder::TextureEncoder(std::span<const BlockSource> sources, std::span<const double> object_area,
                               LeafLoader load, const EncodeSettings& settings)
    : sources_(sources.begin(), sources.end()),
      object_area_(object_area.begin(), object_area.end()),
      load_(std::move(load)),
      settings_(settings) {
  std::vector<size_t> object_leaves(object_area_.size(), 0);
  for (size_t b = 0; b < sources_.size(); ++b) {
    if (sources_[b].object >= object_area_.size())
      throw internal_error("block {} of object {} with {} objects", b, sources_[b].object, object_area_.size());
    if (sources_[b].unseen.size() >= leaf_count(sources_[b]))
      throw internal_error("block {}: the object is unseen at every sample", b);
    if (!sources_[b].environment.face_size)
      object_leaves[sources_[b].object] += leaf_count(sources_[b]) - sources_[b].unseen.size();
    for (Layer l : sources_[b].layers) units_.push_back({b, l});
  }
  const std::vector<double> ladder = quality_ladder(settings_.codec);
  ThreadPool pool(settings_.threads);

  // Pass 1: schedules and the rate–distortion curve of every level image.
  struct Measured {
    std::vector<Shift> schedule;
    std::vector<std::vector<AllocationItem>> items;  // per level, per cell
  };
  std::vector<Measured> measured(units_.size());
  const auto start = Clock::now();
  pool.parallel_for(0, units_.size(), [&](size_t u) {
    const auto [block, layer] = units_[u];
    const BlockSource& source = sources_[block];
    const std::vector<LevelImage> leaves = coded_leaves(load_, source, block, layer, settings_.gamma);
    Measured& m = measured[u];
    m.schedule = schedule_for(leaves, source.count);
    const LaplacianPyramid pyramid = LaplacianPyramid::build(leaves, source.count, m.schedule);
    m.items.resize(pyramid.level_count());
    for (size_t k = 0; k < pyramid.level_count(); ++k) {
      const std::vector<uint32_t> seen = seen_per_cell(source, pyramid, k);
      for (uint32_t c = 0; c < pyramid.level(k).size(); ++c) {
        const LevelImage& image = pyramid.level(k)[c];
        AllocationItem item;
        item.group = source.object;
        item.share = source.weight * double(seen[c]) / double(object_leaves[source.object]);
        item.capped = !source.environment.face_size;
        item.curve.push_back({-std::numeric_limits<double>::infinity(), 0, energy(image)});
        if (seen[c] == 0) {  // adds only to unseen samples: never coded
          m.items[k].push_back(std::move(item));
          continue;
        }
        // The pack stores streams without their level header (level_codec.h): count what it stores.
        std::vector<uint8_t> header;
        write_level_header(header,
                           {.codec = settings_.codec, .version = 1, .width = image.width, .height = image.height});
        for (RatePoint p : rate_distortion_curve(image, settings_.codec, ladder)) {
          p.bytes -= header.size();
          item.curve.push_back(p);
        }
        m.items[k].push_back(std::move(item));
      }
    }
  });
  out_.measure_seconds = seconds_since(start);

  // The content's structure: blocks, pyramids and the image table, in unit order.
  out_.blocks.resize(sources_.size());
  for (size_t b = 0; b < sources_.size(); ++b) {
    out_.blocks[b].object = sources_[b].object;
    out_.blocks[b].first = sources_[b].first;
    out_.blocks[b].count = sources_[b].count;
    out_.blocks[b].chart = sources_[b].chart;
    out_.blocks[b].unseen = sources_[b].unseen;
    out_.blocks[b].environment = sources_[b].environment;
  }
  for (size_t u = 0; u < units_.size(); ++u) {
    const auto [block, layer] = units_[u];
    LayerPyramid& pyramid = out_.blocks[block].layers[size_t(layer)];
    schedules_.push_back(measured[u].schedule);
    for (size_t k = 0; k < measured[u].schedule.size(); ++k) {
      pyramid.levels.push_back({measured[u].schedule[k], static_cast<uint32_t>(out_.images.size())});
      for (AllocationItem& item : measured[u].items[k]) {
        out_.images.push_back({settings_.codec, sources_[block].chart.width, sources_[block].chart.height,
                               static_cast<uint32_t>(block), layer, static_cast<uint32_t>(k)});
        items_.push_back(std::move(item));
      }
    }
  }
  out_.streams.resize(out_.images.size());
}

std::vector<Shift> TextureEncoder::schedule_for(std::span<const LevelImage> leaves,
                                                std::span<const uint32_t> count) const {
  // Dimensions along which every leaf is the same — the diffuse layer along a viewpoint
  // dimension — stay collapsed until one last level, whose detail is zero and is never coded:
  // the other dimensions get the pyramid they would get alone, and nothing is stored twice.
  const std::vector<bool> constant = constant_dimensions(leaves, count);
  std::vector<uint32_t> varying(count.begin(), count.end());
  for (size_t d = 0; d < count.size(); ++d)
    if (constant[d]) varying[d] = 1;
  const std::vector<LevelImage> kept = leaves_at_first_index(leaves, count, constant);
  std::vector<Shift> schedule = settings_.adaptive
                                    ? adaptive_schedule(kept, varying,
                                                        [&](const LevelImage& image) {
                                                          return estimate_dct_bytes(image, settings_.search_quality);
                                                        })
                                    : uniform_schedule(varying);
  bool collapsed = false;
  for (Shift& level : schedule)
    for (size_t d = 0; d < count.size(); ++d)
      if (constant[d]) level[d] = halvings_to_one(count[d]), collapsed |= level[d] > 0;
  if (collapsed) schedule.push_back(Shift(count.size(), 0));
  return schedule;
}

EncodedTextures TextureEncoder::code(size_t budget_bytes) {
  EncodedTextures out = out_;
  auto start = Clock::now();
  AllocationSettings allocation;
  allocation.budget_bytes = budget_bytes;
  allocation.group_area = object_area_;
  allocation.alpha = settings_.alpha;
  out.allocation = allocate_storage(items_, allocation);
  out.object_mse = out.allocation.group_mse;
  out.allocate_seconds = seconds_since(start);

  // Pass 2: the same pyramids again, each image coded at its chosen point.
  start = Clock::now();
  ThreadPool pool(settings_.threads);
  pool.parallel_for(0, units_.size(), [&](size_t u) {
    const auto [block, layer] = units_[u];
    const BlockSource& source = sources_[block];
    const LayerPyramid& pyramid_info = out.blocks[block].layers[size_t(layer)];
    const std::vector<LevelImage> leaves = coded_leaves(load_, source, block, layer, settings_.gamma);
    const LaplacianPyramid pyramid = LaplacianPyramid::build(leaves, source.count, schedules_[u]);
    for (size_t k = 0; k < pyramid.level_count(); ++k)
      for (uint32_t c = 0; c < pyramid.level(k).size(); ++c) {
        const size_t i = pyramid_info.levels[k].first_image + c;
        const RatePoint& point = items_[i].curve[out.allocation.choice[i]];
        if (point.bytes == 0) continue;  // dropped: decoders add nothing
        const std::vector<uint8_t> stream = encode_level(pyramid.level(k)[c], settings_.codec, point.quality);
        const std::span<const uint8_t> body = level_stream_body(stream);
        out.streams[i].assign(body.begin(), body.end());
        if (out.streams[i].size() != point.bytes)
          throw internal_error("level image {} coded to {} bytes, {} when measured", i, out.streams[i].size(),
                               point.bytes);
      }
  });
  out.code_seconds = seconds_since(start);
  return out;
}

}  // namespace rayfold::codec
