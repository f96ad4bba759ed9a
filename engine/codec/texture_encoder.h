#pragma once
// Compresses an object's inferred textures over parameter space (docs/design.md, "Texture compression"): per
// object, block and lighting layer a Laplacian pyramid of the gamma-corrected level-0 textures
// (adaptive or uniform schedule), a rate–distortion curve for every level image, one storage
// allocation over all of them under the byte budget, then the chosen points coded.
//
// Textures are read twice through the loader — once to measure the curves, once to code —
// so memory holds one block's leaves per worker rather than the whole space.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "engine/codec/content.h"
#include "engine/codec/level_image.h"
#include "engine/codec/storage_allocation.h"

namespace rayfold::codec {

// One object over one block, as the encoder is given it: its texture's layers, or one of its
// environment maps (then `chart` is the cube atlas's size and `environment` says the rest).
struct BlockSource {
  uint32_t object = 0;
  std::vector<uint32_t> first, count;  // the block's samples per dimension
  BlockChart chart;
  std::vector<Layer> layers{Layer::Diffuse, Layer::Specular};
  EnvironmentChart environment;
  // The weight of its error on the screen relative to a texture's (a map's: its reflector's mean
  // Fresnel factor, as the error is seen through it); maps stay out of the α cap.
  double weight = 1.0;
  // Leaves (block order, ascending) where the object was not inferred because it covers no
  // pixel enough: their error counts for nothing, and an image that adds to them alone is
  // never coded. The loader gives an empty image there.
  std::vector<uint32_t> unseen;
};

struct EncodeSettings {
  LevelCodec codec = LevelCodec::Dct;
  double alpha = 1.25;         // the per-object MSE cap of the allocation's second pass
  float gamma = 2.2f;          // code x^(1/gamma) (thesis 4.6)
  bool adaptive = true;        // greedy adaptive schedules, else uniform halving
  double search_quality = 16;  // the quantizer the adaptive search compares schedules at
  unsigned threads = 0;        // 0: all cores
};

// The linear level-0 textures of one block and layer, one per sample in block order (row-major
// over count, dimension 0 fastest), each chart.width × chart.height (0 × 0 at unseen leaves).
// Environment layers come already coded, as cube atlases (cube_atlas.h).
using LeafLoader = std::function<std::vector<LevelImage>(size_t block, Layer layer)>;

struct EncodedTextures {
  std::vector<ObjectBlock> blocks;  // with pyramids; in the order of the sources
  std::vector<ImageEntry> images;
  std::vector<std::vector<uint8_t>> streams;  // per image; empty: the image is zero
  Allocation allocation;                      // over every level image, in image order
  std::vector<double> object_mse;             // the allocation's estimate per object (gamma domain)
  double measure_seconds = 0, allocate_seconds = 0, code_seconds = 0;
};

class TextureEncoder {
 public:
  // `object_area[o]`: object o's screen area (mean covered pixels per sample), the weight of
  // its error in the allocation. Measures every pyramid's curves (the first pass).
  TextureEncoder(std::span<const BlockSource> sources, std::span<const double> object_area, LeafLoader load,
                 const EncodeSettings& settings);

  // The content's structure before any image is coded: blocks with pyramids, and the image
  // table (streams still empty) — enough to size the container around the images.
  const EncodedTextures& structure() const { return out_; }

  // Allocates `budget_bytes` over the level images and codes them (the second pass).
  EncodedTextures code(size_t budget_bytes);

 private:
  std::vector<std::vector<uint8_t>> schedule_for(std::span<const LevelImage> leaves,
                                                 std::span<const uint32_t> count) const;

  std::vector<BlockSource> sources_;
  std::vector<double> object_area_;
  LeafLoader load_;
  EncodeSettings settings_;
  std::vector<std::pair<size_t, Layer>> units_;
  std::vector<std::vector<std::vector<uint8_t>>> schedules_;  // per unit, the pyramid's level shifts
  std::vector<AllocationItem> items_;                         // per image
  EncodedTextures out_;
};

}  // namespace rayfold::codec
