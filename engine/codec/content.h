#pragma once
// Compiled content: everything the player needs besides the coded level images themselves
// (docs/design.md, "Texture compression"). The encoder fills it, `.rfpack` stores it (docs/rfpack.md), the
// decoders read it. Images are referenced by index into ContentInfo::images; their bytes are
// self-describing codec streams (level_codec.h).

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "engine/codec/level_image.h"
#include "engine/gpu/chart_mapping.h"
#include "engine/gpu/filter_mode.h"

namespace rayfold::codec {

enum class Layer : uint8_t { Diffuse = 0, Specular = 1 };
constexpr int kLayerCount = 2;
const char* to_string(Layer layer);

// An object's texture domain within one block: the chart the textures were inferred in.
struct BlockChart {
  uint32_t width = 0, height = 0;            // power-of-two texture (MIP level 0)
  uint32_t used_width = 0, used_height = 0;  // used region from texel 0
  gpu::ChartMapping mapping;                 // branch cut, affine map, addressing, as inferred
};

// One level of a Laplacian pyramid over a block's parameter samples. Level k holds one image
// per cell of its grid; shift[d] is how many times the leaves were halved along dimension d to
// reach it, so leaf i (block-local index per dimension) reads cell i[d] >> shift[d], and the grid
// is ⌈count[d] / 2^shift[d]⌉ cells. Images are numbered first_image + row-major cell index
// (dimension 0 fastest).
struct PyramidLevel {
  std::vector<uint8_t> shift;
  uint32_t first_image = 0;
};

// Levels top (one image, the block's average) first; the last level has every shift 0.
struct LayerPyramid {
  std::vector<PyramidLevel> levels;
};

// One object over one of its parameter blocks.
struct ObjectBlock {
  uint32_t object = 0;                 // index into ContentInfo::objects
  std::vector<uint32_t> first, count;  // the block's samples: [first, first + count) per dimension
  BlockChart chart;
  // Leaves (block-local, row-major over count, dimension 0 fastest; ascending) at which the
  // object covers no pixel enough to be inferred: no image is spent on them alone, and a decoder
  // adds up what the levels above give there (a blend of the seen neighbours), drawn where the
  // object shows at most faintly.
  std::vector<uint32_t> unseen;
  std::array<LayerPyramid, kLayerCount> layers;  // diffuse, specular
};

// What one coded image is, for inspection and for decoders that check what they read.
struct ImageEntry {
  LevelCodec codec = LevelCodec::Dct;
  uint32_t width = 0, height = 0;
  uint32_t block = 0;  // index into ContentInfo::blocks
  Layer layer = Layer::Diffuse;
  uint32_t level = 0;  // index into the layer pyramid's levels
};

struct ContentInfo {
  uint32_t frame_width = 0, frame_height = 0;             // the space's image size
  std::vector<uint32_t> samples;                          // parameter samples per dimension
  float gamma = 2.2f;                                     // images code x^(1/gamma); decoders raise to gamma
  gpu::FilterMode filter = gpu::FilterMode::Anisotropic;  // the sampler the textures were inferred for
  std::vector<std::string> objects;                       // scene object names, in scene order
  std::vector<ObjectBlock> blocks;
  std::vector<ImageEntry> images;
};

// The block-local leaf index (row-major over count, dimension 0 fastest) of a sample inside
// the block, and whether the object is unseen there.
uint32_t leaf_in_block(const ObjectBlock& block, std::span<const uint32_t> sample);
bool is_unseen(const ObjectBlock& block, std::span<const uint32_t> sample);

// Throws a bad-input Error naming the first inconsistency: a zero size or count, a block outside
// the sample grid or overlapping another block of its object, a shift vector of the wrong length,
// a pyramid whose top is not one image or whose last level is not the leaves, an image index out
// of range or used twice or never, an image entry whose block, layer or level disagree with the
// pyramid that references it. Readers call it so decoders can index without checking again.
void check_consistency(const ContentInfo& info);

}  // namespace rayfold::codec
