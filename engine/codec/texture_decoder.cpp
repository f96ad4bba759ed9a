#include "engine/codec/texture_decoder.h"

#include "engine/codec/cube_atlas.h"
#include "engine/codec/laplacian_pyramid.h"
#include "engine/codec/level_codec.h"
#include "engine/core/error.h"
#include "engine/image/color.h"

namespace rayfold::codec {

TextureDecoder::TextureDecoder(const ContentInfo& info, std::function<std::span<const uint8_t>(size_t)> stream)
    : info_(info), stream_(std::move(stream)) {}

std::optional<size_t> TextureDecoder::block_of(uint32_t object, std::span<const uint32_t> sample) const {
  return find_block(object, std::nullopt, sample);
}

std::optional<size_t> TextureDecoder::environment_block_of(uint32_t object, Layer layer,
                                                           std::span<const uint32_t> sample) const {
  return find_block(object, layer, sample);
}

std::optional<size_t> TextureDecoder::find_block(uint32_t object, std::optional<Layer> environment,
                                                 std::span<const uint32_t> sample) const {
  for (size_t b = 0; b < info_.blocks.size(); ++b) {
    const ObjectBlock& block = info_.blocks[b];
    if (block.object != object || block.first.size() != sample.size()) continue;
    if (block.is_environment_map() != environment.has_value()) continue;
    if (environment && environment_layer(block) != *environment) continue;
    bool inside = true;
    for (size_t d = 0; d < sample.size() && inside; ++d)
      inside = sample[d] >= block.first[d] && sample[d] < block.first[d] + block.count[d];
    if (inside) return b;
  }
  return std::nullopt;
}

const LevelImage& TextureDecoder::level_image(size_t index) {
  auto it = decoded_.find(index);
  if (it != decoded_.end()) return it->second;
  const ImageEntry& entry = info_.images.at(index);
  const std::span<const uint8_t> bytes = stream_(index);
  LevelImage image = bytes.empty() ? LevelImage(entry.width, entry.height)
                                   : decode_level_body(bytes, entry.codec, entry.width, entry.height);
  if (image.width != entry.width || image.height != entry.height)
    throw bad_input("level image {} decodes to {}x{}, the content says {}x{}", index, image.width, image.height,
                    entry.width, entry.height);
  ++images_decoded_;
  return decoded_.emplace(index, std::move(image)).first->second;
}

LevelImage TextureDecoder::decode_coded(size_t block_index, Layer layer, std::span<const uint32_t> sample) {
  const ObjectBlock& block = info_.blocks.at(block_index);
  const LayerPyramid& pyramid = block.layers[size_t(layer)];
  if (pyramid.levels.empty()) return LevelImage(block.chart.width, block.chart.height);  // a layer it lacks
  std::vector<uint32_t> leaf(sample.size());
  for (size_t d = 0; d < sample.size(); ++d) {
    if (sample[d] < block.first[d] || sample[d] >= block.first[d] + block.count[d])
      throw internal_error("sample outside block {}", block_index);
    leaf[d] = sample[d] - block.first[d];
  }
  std::vector<Shift> schedule;
  for (const PyramidLevel& level : pyramid.levels) schedule.push_back(level.shift);
  return reconstruct_leaf(block.count, schedule, leaf, [&](size_t k, uint32_t cell) -> const LevelImage& {
    return level_image(pyramid.levels[k].first_image + cell);
  });
}

std::vector<Image> TextureDecoder::decode_environment(size_t block_index, std::span<const uint32_t> sample) {
  const ObjectBlock& block = info_.blocks.at(block_index);
  if (!block.is_environment_map()) throw internal_error("block {} is not an environment map's", block_index);
  const Layer layer = environment_layer(block);
  return cube_levels(decode_coded(block_index, layer, sample), block.environment.face_size,
                     layer == Layer::EnvironmentLocal, info_.gamma);
}

LevelImage TextureDecoder::decode_linear(size_t block, Layer layer, std::span<const uint32_t> sample) {
  LevelImage image = decode_coded(block, layer, sample);
  for (float& v : image.rgb) v = gamma_decode(std::max(v, 0.0f), info_.gamma);
  return image;
}

}  // namespace rayfold::codec
