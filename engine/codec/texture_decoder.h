#pragma once
// The CPU reference decoder of compiled textures (docs/design.md, "Texture compression"): any object's texture at
// any parameter sample, as the sum of one decoded image per pyramid level (nearest sample),
// raised back from the coded gamma domain to linear radiance. The player does the same on the
// GPU and is tested against this.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <vector>

#include "engine/codec/content.h"
#include "engine/codec/level_image.h"
#include "engine/image/image.h"

namespace rayfold::codec {

class TextureDecoder {
 public:
  // `stream(i)` gives the stored bytes of image i (a level stream without its header, as the
  // .rfpack holds them; empty: a zero image); they must outlive
  // the decoder's calls.
  TextureDecoder(const ContentInfo& info, std::function<std::span<const uint8_t>(size_t)> stream);

  // The block of `object`'s texture that holds the sample with per-dimension index `sample`;
  // none when the object has no texture there (no sample of that block saw it).
  std::optional<size_t> block_of(uint32_t object, std::span<const uint32_t> sample) const;
  // The same for one of its environment maps (Layer::EnvironmentLocal or EnvironmentDistant).
  std::optional<size_t> environment_block_of(uint32_t object, Layer layer, std::span<const uint32_t> sample) const;

  // The layer at `sample` in the coded domain: Σ over levels, before inverse gamma.
  LevelImage decode_coded(size_t block, Layer layer, std::span<const uint32_t> sample);
  // The layer's linear level-0 texture at `sample` (inverse gamma of decode_coded).
  LevelImage decode_linear(size_t block, Layer layer, std::span<const uint32_t> sample);

  // An environment map's block at `sample`: its linear cube chain (cube_atlas.h's cube_levels).
  std::vector<Image> decode_environment(size_t block, std::span<const uint32_t> sample);

  // Decoded level images are kept until clear(): decoding a whole block costs each image once.
  void clear() { decoded_.clear(); }
  size_t images_decoded() const { return images_decoded_; }

 private:
  const LevelImage& level_image(size_t index);
  std::optional<size_t> find_block(uint32_t object, std::optional<Layer> environment,
                                   std::span<const uint32_t> sample) const;

  const ContentInfo& info_;
  std::function<std::span<const uint8_t>(size_t)> stream_;
  std::map<size_t, LevelImage> decoded_;
  size_t images_decoded_ = 0;
};

}  // namespace rayfold::codec
