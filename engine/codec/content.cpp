// The content model's names and its consistency check (every index and shift a decoder relies on).

#include "engine/codec/content.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <span>
#include <unordered_set>

#include "engine/codec/cube_atlas.h"
#include "engine/core/error.h"

namespace rayfold::codec {

const char* to_string(Layer layer) {
  switch (layer) {
    case Layer::Diffuse: return "diffuse";
    case Layer::Specular: return "specular";
    case Layer::EnvironmentLocal: return "local";
    case Layer::EnvironmentDistant: return "distant";
  }
  return "?";
}

Layer environment_layer(const ObjectBlock& block) {
  return block.layers[size_t(Layer::EnvironmentLocal)].levels.empty() ? Layer::EnvironmentDistant
                                                                      : Layer::EnvironmentLocal;
}

namespace {

bool is_power_of_two(uint32_t v) { return v != 0 && (v & (v - 1)) == 0; }

bool all_finite(std::span<const float> values) {
  return std::all_of(values.begin(), values.end(), [](float v) { return std::isfinite(v); });
}

void check_chart(const BlockChart& c, const std::string& where) {
  if (!is_power_of_two(c.width) || !is_power_of_two(c.height))
    throw bad_input("{}: texture size {}x{} is not a power of two", where, c.width, c.height);
  if (c.used_width == 0 || c.used_height == 0 || c.used_width > c.width || c.used_height > c.height)
    throw bad_input("{}: used region {}x{} is empty or exceeds the {}x{} texture", where, c.used_width, c.used_height,
                    c.width, c.height);
  const glm::mat3x2& m = c.mapping.uv_to_texture;
  const float numbers[] = {m[0][0], m[1][0], m[2][0], m[0][1], m[1][1], m[2][1], c.mapping.cut.x, c.mapping.cut.y};
  if (!all_finite(numbers)) throw bad_input("{}: chart has non-finite numbers", where);
}

// What a block holds: a texture (0) or one environment layer.
int block_kind(const ObjectBlock& b) { return b.is_environment_map() ? int(environment_layer(b)) : 0; }

// An environment map's atlas and impostors (the chart is the atlas's size, used whole).
void check_environment(const ObjectBlock& b, uint64_t leaves, const std::string& where) {
  const EnvironmentChart& e = b.environment;
  if (!is_power_of_two(e.face_size) || e.face_size > 4096)
    throw bad_input("{}: cube faces {} texels wide (not a power of two up to 4096)", where, e.face_size);
  const bool coverage = environment_layer(b) == Layer::EnvironmentLocal;
  const BlockChart& c = b.chart;
  if (c.width != cube_atlas_width(e.face_size, coverage) || c.height != cube_atlas_height(e.face_size) ||
      c.used_width != c.width || c.used_height != c.height)
    throw bad_input("{}: a {}x{} atlas for cube faces {} wide", where, c.width, c.height, e.face_size);
  if (e.impostors.size() != 1 && e.impostors.size() != leaves)
    throw bad_input("{}: {} impostors for {} samples", where, e.impostors.size(), leaves);
  for (const MapImpostor& i : e.impostors) {
    const float numbers[] = {i.center.x,      i.center.y, i.center.z, i.half_extent.x, i.half_extent.y,
                             i.half_extent.z, i.origin.x, i.origin.y, i.origin.z};
    if (i.shape > 2) throw bad_input("{}: an impostor of unknown shape {}", where, i.shape);
    if (!all_finite(numbers)) throw bad_input("{}: an impostor has non-finite numbers", where);
    if (!(i.half_extent.x > 0.0f && i.half_extent.y > 0.0f && i.half_extent.z > 0.0f))
      throw bad_input("{}: an impostor has no volume", where);
  }
}

// Blocks of one object and kind must not overlap, or a parameter sample would have two
// textures (or maps). A sweep over dimension 0 keeps this near-linear for blocks that tile the grid.
void check_no_overlap(const ContentInfo& info) {
  std::vector<uint32_t> order(info.blocks.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
    const ObjectBlock &x = info.blocks[a], &y = info.blocks[b];
    if (x.object != y.object) return x.object < y.object;
    if (block_kind(x) != block_kind(y)) return block_kind(x) < block_kind(y);
    return x.first[0] < y.first[0];
  });
  for (size_t i = 0; i < order.size(); ++i) {
    const ObjectBlock& a = info.blocks[order[i]];
    const uint64_t end0 = uint64_t{a.first[0]} + a.count[0];
    for (size_t j = i + 1; j < order.size(); ++j) {
      const ObjectBlock& b = info.blocks[order[j]];
      if (b.object != a.object || block_kind(b) != block_kind(a) || b.first[0] >= end0) break;
      bool overlap = true;
      for (size_t d = 0; d < a.first.size() && overlap; ++d)
        overlap = uint64_t{b.first[d]} < uint64_t{a.first[d]} + a.count[d] &&
                  uint64_t{a.first[d]} < uint64_t{b.first[d]} + b.count[d];
      if (overlap)
        throw bad_input("content: blocks {} and {} of object '{}' overlap", std::min(order[i], order[j]),
                        std::max(order[i], order[j]), info.objects[a.object]);
    }
  }
}

}  // namespace

uint32_t leaf_in_block(const ObjectBlock& block, std::span<const uint32_t> sample) {
  uint32_t leaf = 0;
  for (size_t d = block.count.size(); d-- > 0;) leaf = leaf * block.count[d] + (sample[d] - block.first[d]);
  return leaf;
}

bool is_unseen(const ObjectBlock& block, std::span<const uint32_t> sample) {
  return !block.unseen.empty() &&
         std::binary_search(block.unseen.begin(), block.unseen.end(), leaf_in_block(block, sample));
}

void check_consistency(const ContentInfo& info) {
  if (info.frame_width == 0 || info.frame_height == 0)
    throw bad_input("content: frame size {}x{} is empty", info.frame_width, info.frame_height);
  if (info.samples.empty()) throw bad_input("content: the parameter space has no dimensions");
  const size_t dims = info.samples.size();
  for (size_t d = 0; d < dims; ++d)
    if (info.samples[d] == 0) throw bad_input("content: dimension {} has 0 samples", d);
  if (!std::isfinite(info.gamma) || info.gamma <= 0.0f)
    throw bad_input("content: gamma {} is not positive", info.gamma);
  if (static_cast<unsigned>(info.filter) > static_cast<unsigned>(gpu::FilterMode::Anisotropic))
    throw bad_input("content: unknown filter mode {}", static_cast<unsigned>(info.filter));

  std::unordered_set<std::string_view> names;
  for (const std::string& name : info.objects) {
    if (name.empty()) throw bad_input("content: an object has an empty name");
    if (!names.insert(name).second) throw bad_input("content: object '{}' is listed twice", name);
  }

  for (size_t i = 0; i < info.images.size(); ++i) {
    const ImageEntry& e = info.images[i];
    if (e.codec != LevelCodec::Dct && e.codec != LevelCodec::Wavelet)
      throw bad_input("content: image {} has unknown codec {}", i, static_cast<unsigned>(e.codec));
    if (static_cast<unsigned>(e.layer) >= kLayerCount)
      throw bad_input("content: image {} has unknown layer {}", i, static_cast<unsigned>(e.layer));
    if (e.width == 0 || e.height == 0) throw bad_input("content: image {} is {}x{}", i, e.width, e.height);
  }

  std::vector<uint8_t> used(info.images.size(), 0);
  for (size_t b = 0; b < info.blocks.size(); ++b) {
    const ObjectBlock& block = info.blocks[b];
    if (block.object >= info.objects.size())
      throw bad_input("content: block {} belongs to object {}, but there are {} objects", b, block.object,
                      info.objects.size());
    const std::string where = fmt::format("content: block {} (object '{}')", b, info.objects[block.object]);
    if (block.first.size() != dims || block.count.size() != dims)
      throw bad_input("{}: has {} and {} coordinates for a {}-dimensional space", where, block.first.size(),
                      block.count.size(), dims);
    for (size_t d = 0; d < dims; ++d) {
      if (block.count[d] == 0) throw bad_input("{}: count 0 along dimension {}", where, d);
      if (uint64_t{block.first[d]} + block.count[d] > info.samples[d])
        throw bad_input("{}: samples [{}, {}) along dimension {} exceed the {} samples", where, block.first[d],
                        uint64_t{block.first[d]} + block.count[d], d, info.samples[d]);
    }
    uint64_t leaves = 1;
    for (uint32_t c : block.count) leaves *= c;
    // Which pyramids a block has: a texture's a diffuse one (and a specular one unless its
    // reflections are maps), an environment map's exactly one environment pyramid.
    const auto has = [&](Layer l) { return !block.layers[size_t(l)].levels.empty(); };
    if (block.is_environment_map()) {
      if (has(Layer::Diffuse) || has(Layer::Specular) || has(Layer::EnvironmentLocal) == has(Layer::EnvironmentDistant))
        throw bad_input("{}: an environment map's block needs exactly one environment pyramid", where);
      check_environment(block, leaves, where);
    } else {
      if (!has(Layer::Diffuse) || has(Layer::EnvironmentLocal) || has(Layer::EnvironmentDistant))
        throw bad_input("{}: a texture's block needs a diffuse pyramid and no environment pyramid", where);
      if (!block.environment.impostors.empty() || block.environment.split_hull)
        throw bad_input("{}: a texture's block has environment-map fields", where);
      check_chart(block.chart, where);
    }
    for (size_t i = 0; i < block.unseen.size(); ++i) {
      if (block.unseen[i] >= leaves)
        throw bad_input("{}: unseen leaf {} of a block of {} samples", where, block.unseen[i], leaves);
      if (i > 0 && block.unseen[i] <= block.unseen[i - 1])
        throw bad_input("{}: unseen leaves are not ascending ({} after {})", where, block.unseen[i],
                        block.unseen[i - 1]);
    }
    if (block.unseen.size() >= leaves) throw bad_input("{}: the object is unseen at every sample of the block", where);

    for (int l = 0; l < kLayerCount; ++l) {
      const std::vector<PyramidLevel>& levels = block.layers[l].levels;
      const std::string layer_where = fmt::format("{}, {} pyramid", where, to_string(Layer(l)));
      if (levels.empty()) continue;  // a layer the block does not have (checked above)
      for (size_t k = 0; k < levels.size(); ++k) {
        const PyramidLevel& level = levels[k];
        if (level.shift.size() != dims)
          throw bad_input("{}: level {} has {} shifts for a {}-dimensional space", layer_where, k, level.shift.size(),
                          dims);
        // Cells per level, saturating: anything above the image count is out of range anyway.
        uint64_t cells = 1;
        bool single = true;
        for (size_t d = 0; d < dims; ++d) {
          if (level.shift[d] > 32) throw bad_input("{}: level {} shift {} is absurd", layer_where, k, level.shift[d]);
          const uint64_t n = (uint64_t{block.count[d]} + (uint64_t{1} << level.shift[d]) - 1) >> level.shift[d];
          single = single && n == 1;
          cells = std::min<uint64_t>(cells * n, uint64_t{info.images.size()} + 1);
        }
        if (k == 0 && !single) throw bad_input("{}: the top level is more than one image", layer_where);
        if (k > 0) {
          bool finer = false;
          for (size_t d = 0; d < dims; ++d) {
            if (level.shift[d] > levels[k - 1].shift[d])
              throw bad_input("{}: level {} is coarser than level {} along dimension {}", layer_where, k, k - 1, d);
            finer = finer || level.shift[d] < levels[k - 1].shift[d];
          }
          if (!finer) throw bad_input("{}: level {} halves no dimension of level {}", layer_where, k, k - 1);
        }
        if (k + 1 == levels.size() && std::any_of(level.shift.begin(), level.shift.end(), [](uint8_t s) { return s; }))
          throw bad_input("{}: the last level {} is not the leaves (a shift is not 0)", layer_where, k);
        if (uint64_t{level.first_image} + cells > info.images.size())
          throw bad_input("{}: level {} uses images {} to {}, but there are {}", layer_where, k, level.first_image,
                          uint64_t{level.first_image} + cells - 1, info.images.size());
        for (uint64_t i = level.first_image; i < level.first_image + cells; ++i) {
          const ImageEntry& e = info.images[i];
          if (used[i]) throw bad_input("{}: level {} uses image {}, which another level uses too", layer_where, k, i);
          used[i] = 1;
          if (e.block != b || e.layer != Layer(l) || e.level != k)
            throw bad_input("{}: level {} uses image {}, whose entry says block {}, {} level {}", layer_where, k, i,
                            e.block, static_cast<unsigned>(e.layer) < kLayerCount ? to_string(e.layer) : "?", e.level);
          // Level images code the whole texture (the unused part is what regularization made it).
          if (e.width != block.chart.width || e.height != block.chart.height)
            throw bad_input("{}: image {} is {}x{}, the chart {}x{}", layer_where, i, e.width, e.height,
                            block.chart.width, block.chart.height);
        }
      }
    }
  }
  for (size_t i = 0; i < used.size(); ++i)
    if (!used[i]) throw bad_input("content: image {} belongs to no pyramid level", i);
  check_no_overlap(info);
}

}  // namespace rayfold::codec
