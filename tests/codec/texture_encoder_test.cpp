// The texture encoder's handling of what a block's samples do not vary in or do not show: a
// layer constant along a dimension (the diffuse layer along a viewpoint dimension) is coded once,
// not once per sample along it; an object unseen at some samples spends no image on them alone
// and its error there counts for nothing.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/codec/laplacian_pyramid.h"
#include "engine/codec/texture_decoder.h"
#include "engine/codec/texture_encoder.h"
#include "tests/support/synthetic_levels.h"

namespace rayfold::codec {
namespace {

constexpr uint32_t kSize = 32;

BlockSource block(std::vector<uint32_t> count) {
  BlockSource s;
  s.object = 0;
  s.first.assign(count.size(), 0);
  s.count = std::move(count);
  s.chart.width = s.chart.height = kSize;
  s.chart.used_width = s.chart.used_height = kSize;
  return s;
}

// Leaves over 8 views × 4 lights that vary with the light only (`views_matter` false), or with both.
std::vector<LevelImage> leaves(bool views_matter) {
  std::vector<LevelImage> out;
  for (uint32_t light = 0; light < 4; ++light)
    for (uint32_t view = 0; view < 8; ++view)
      out.push_back(test::smooth_textured(kSize, kSize, 1 + light + (views_matter ? 4 * view : 0)));
  return out;
}

// The diffuse layer as given, the specular layer all zero.
EncodedTextures encode(const BlockSource& source, const std::vector<LevelImage>& diffuse, size_t budget) {
  const std::vector<double> area = {1000.0};
  TextureEncoder encoder(
      std::span(&source, 1), area,
      [&](size_t, Layer layer) {
        if (layer == Layer::Diffuse) return diffuse;
        return std::vector<LevelImage>(diffuse.size(), LevelImage(kSize, kSize));
      },
      EncodeSettings{.threads = 1});
  return encoder.code(budget);
}

TEST(TextureEncoder, ALayerConstantAlongADimensionIsCodedOnceAlongIt) {
  const BlockSource source = block({8, 4});
  // Four distinct textures, each repeated over 8 views, against the same four coded alone.
  const EncodedTextures repeated = encode(source, leaves(false), 4000);
  size_t nonzero = 0, detail_only_along_views = 0;
  for (size_t i = 0; i < repeated.images.size(); ++i) {
    const ImageEntry& e = repeated.images[i];
    if (e.layer != Layer::Diffuse) continue;
    nonzero += !repeated.streams[i].empty();
    const Shift& shift = repeated.blocks[0].layers[0].levels[e.level].shift;
    const Shift& above = repeated.blocks[0].layers[0].levels[std::max<uint32_t>(e.level, 1) - 1].shift;
    // A level that refines only the view dimension adds detail the leaves do not have.
    if (e.level > 0 && shift[1] == above[1] && shift[0] < above[0]) {
      ++detail_only_along_views;
      EXPECT_TRUE(repeated.streams[i].empty()) << "image " << i << " at level " << e.level;
    }
  }
  EXPECT_GT(detail_only_along_views, 0u);
  // At the same budget, the four distinct textures repeated over 8 views come out as well as
  // the four coded in a block of their own.
  const BlockSource lights_only = block({1, 4});
  std::vector<LevelImage> four;
  for (uint32_t light = 0; light < 4; ++light) four.push_back(test::smooth_textured(kSize, kSize, 1 + light));
  const EncodedTextures alone = encode(lights_only, four, 4000);
  std::printf("estimated MSE at 4000 bytes: repeated over 8 views %.4g, alone %.4g; coded images %zu\n",
              repeated.object_mse[0], alone.object_mse[0], nonzero);
  // Measured: the same estimated MSE (2.769e-05 both) — the repeated views cost nothing.
  EXPECT_LE(repeated.object_mse[0], 1.02 * alone.object_mse[0]);
}

TEST(TextureEncoder, UnseenLeavesCostNothingAndDecodeToTheirNeighbours) {
  BlockSource source = block({8, 4});
  source.unseen = {6, 7, 14, 15, 22, 23, 30, 31};  // the last two views, at every light
  std::vector<LevelImage> diffuse = leaves(true);
  for (uint32_t leaf : source.unseen) diffuse[leaf] = LevelImage(0, 0);  // not inferred there
  const EncodedTextures coded = encode(source, diffuse, 6000);
  EXPECT_EQ(coded.blocks[0].unseen, source.unseen);
  const ObjectBlock& b = coded.blocks[0];
  size_t only_unseen = 0;
  for (size_t i = 0; i < coded.images.size(); ++i) {
    const ImageEntry& e = coded.images[i];
    const PyramidLevel& level = b.layers[size_t(e.layer)].levels[e.level];
    const uint32_t cell = uint32_t(i - level.first_image);
    bool any_seen = false;
    for (uint32_t leaf = 0; leaf < 32; ++leaf) {
      const std::vector<uint32_t> at = {leaf % 8, leaf / 8};
      if (level_cell(b.count, level.shift, at) == cell)
        any_seen |= !std::binary_search(source.unseen.begin(), source.unseen.end(), leaf);
    }
    if (any_seen) continue;
    ++only_unseen;
    EXPECT_TRUE(coded.streams[i].empty()) << "image " << i;
  }
  EXPECT_GE(only_unseen, 8u);  // the leaves' level alone has one per unseen leaf and layer
  // The decoded texture at an unseen leaf is finite and within the range of its seen neighbours.
  ContentInfo info;
  info.frame_width = info.frame_height = 8;
  info.samples = {8, 4};
  info.objects = {"object"};
  info.blocks = coded.blocks;
  info.images = coded.images;
  check_consistency(info);
  TextureDecoder decoder(info, [&](size_t i) { return std::span<const uint8_t>(coded.streams[i]); });
  const LevelImage at_unseen = decoder.decode_linear(0, Layer::Diffuse, std::vector<uint32_t>{7, 2});
  for (float v : at_unseen.rgb) {
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_GE(v, -0.05f);
    EXPECT_LE(v, 1.2f);
  }
}

}  // namespace
}  // namespace rayfold::codec
