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

#include <glm/vec3.hpp>

#include "engine/codec/level_image.h"
#include "engine/gpu/chart_mapping.h"
#include "engine/gpu/filter_mode.h"

namespace rayfold::codec {

// What a level image is a layer of: an object's texture (its diffuse and specular lighting
// layers) or one of a reflector's two environment maps (docs/design.md, "Environment maps"): the
// local map, premultiplied RGB with its coverage, composited over the distant map.
enum class Layer : uint8_t { Diffuse = 0, Specular = 1, EnvironmentLocal = 2, EnvironmentDistant = 3 };
constexpr int kLayerCount = 4;
constexpr int kTextureLayerCount = 2;  // diffuse and specular, the first two
const char* to_string(Layer layer);
constexpr bool is_environment(Layer layer) { return layer >= Layer::EnvironmentLocal; }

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

// An environment map's impostor as the content stores it: rayfold::Impostor's numbers
// (engine/scene/impostor.h), kept here so the codec does not depend on scenes.
struct MapImpostor {
  uint8_t shape = 0;  // ImpostorShape: 0 box, 1 sphere, 2 ellipsoid
  glm::vec3 center{0.0f}, half_extent{1.0f}, origin{0.0f};
  bool operator==(const MapImpostor&) const = default;
};

// A reflector's environment map over a block: one cube map per sample, coded as a cube atlas
// (cube_atlas.h; the block's chart is the atlas's size), looked up through an impostor.
struct EnvironmentChart {
  uint32_t face_size = 0;  // 0: the block is a texture's
  // Triangles of the reflector's convex hull see no local light and read the distant map alone
  // (the local map then holds the reflector's reflections of itself).
  bool split_hull = false;
  // One impostor for every leaf, or one per leaf (block order) where the reflector moves.
  std::vector<MapImpostor> impostors;
  const MapImpostor& impostor(uint32_t leaf) const { return impostors[impostors.size() == 1 ? 0 : leaf]; }
};

// One object over one of its parameter blocks: its texture, or one of its environment maps.
struct ObjectBlock {
  uint32_t object = 0;                 // index into ContentInfo::objects
  std::vector<uint32_t> first, count;  // the block's samples: [first, first + count) per dimension
  BlockChart chart;
  // Leaves (block-local, row-major over count, dimension 0 fastest; ascending) at which the
  // object covers no pixel enough to be inferred: no image is spent on them alone, and a decoder
  // adds up what the levels above give there (a blend of the seen neighbours), drawn where the
  // object shows at most faintly.
  std::vector<uint32_t> unseen;
  // By Layer: a texture's block has a diffuse pyramid and a specular one (empty for a reflector
  // whose maps carry its reflections); an environment map's block one environment pyramid.
  std::array<LayerPyramid, kLayerCount> layers;
  EnvironmentChart environment;
  bool is_environment_map() const { return environment.face_size != 0; }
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

// The one environment layer an environment map's block codes.
Layer environment_layer(const ObjectBlock& block);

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
