// The player against the engine's CPU reference (docs/design.md, "The player"): the GPU half of level
// decoding against the CPU decoder, the textures built on the GPU against the CPU decoder's
// sum + inverse gamma + MIP rebuild, and played frames against the reference raster of the
// CPU-decoded textures; then the cache's decode counts along trajectories.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "engine/codec/content_raster.h"
#include "engine/codec/laplacian_pyramid.h"
#include "engine/codec/level_codec.h"
#include "engine/codec/texture_decoder.h"
#include "engine/gpu/chart_mip_chain.h"
#include "player/level_decoder.h"
#include "player/player.h"
#include "player/texture_builder.h"
#include "tests/support/test_content.h"
#include "tests/support/vulkan_fixture.h"

namespace rayfold::player {
namespace {

class PlayerTest : public test::VulkanTest {
 protected:
  void SetUp() override {
    VulkanTest::SetUp();
    std::string error;
    const test::TestContent made = test::test_content(&error);
    ASSERT_FALSE(made.pack.empty()) << "building the test content failed:\n" << error;
    content_.emplace(PlaybackContent::open(made.pack));
  }
  void release_resources() override { content_.reset(); }

  const PlaybackContent& content() const { return *content_; }
  const codec::ContentInfo& info() const { return content_->pack.info(); }

  std::vector<uint32_t> sample_index(size_t linear) const {
    const std::vector<int> m = content().space.multi_index(linear);
    return {m.begin(), m.end()};
  }
  ParameterPoint point_of(size_t linear) const {
    const std::vector<int> m = content().space.multi_index(linear);
    return {m.begin(), m.end()};
  }

  std::optional<PlaybackContent> content_;
};

TEST_F(PlayerTest, GpuInverseDctEqualsTheCpuDecoder) {
  LevelDecoder decoder(context(), content().pack, 2);
  std::vector<uint32_t> images(info().images.size());
  for (uint32_t i = 0; i < images.size(); ++i) images[i] = i;
  decoder.finish_entropy(images);
  std::vector<gpu::Buffer> decoded;
  context().submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    decoded = decoder.record_decode(cmd, images);
    gpu::barrier_to_host(cmd);
  });
  size_t dct_images = 0, nonzero = 0;
  for (uint32_t i : images) {
    const codec::ImageEntry& e = info().images[i];
    const std::span<const uint8_t> body = content().pack.image(i);
    const codec::LevelImage cpu = body.empty() ? codec::LevelImage(e.width, e.height)
                                               : codec::decode_level_body(body, e.codec, e.width, e.height);
    const std::vector<float> gpu = decoded[i].download<float>(context(), cpu.rgb.size());
    // Float tolerance: the CPU and the shader sum the same 8 + 8 products in different orders
    // and with different cosines (std::cos vs the device's); coded values are of order 1.
    float worst = 0;
    for (size_t k = 0; k < gpu.size(); ++k) worst = std::max(worst, std::abs(gpu[k] - cpu.rgb[k]));
    EXPECT_LT(worst, 2e-5f) << "image " << i;
    dct_images += e.codec == codec::LevelCodec::Dct;
    nonzero += !body.empty();
  }
  EXPECT_GT(dct_images, 0u);
  EXPECT_GT(nonzero, 0u);
}

TEST_F(PlayerTest, GpuTexturesEqualTheCpuDecoderWithRebuiltMips) {
  codec::TextureDecoder cpu(info(), [&](size_t i) { return content().pack.image(i); });
  LevelDecoder decoder(context(), content().pack, 2);
  TextureBuilder builder(context(), info().filter, info().gamma);
  size_t checked = 0;
  for (size_t s = 0; s < content().space.sample_count(); s += 3) {
    const std::vector<uint32_t> sample = sample_index(s);
    for (uint32_t o = 0; o < info().objects.size(); ++o) {
      const std::optional<size_t> block = cpu.block_of(o, sample);
      if (!block) continue;
      const codec::ObjectBlock& b = info().blocks[*block];
      // The CPU reference: both layers decoded to linear and summed, MIPs by decimation.
      codec::LevelImage level0 = cpu.decode_linear(*block, codec::Layer::Diffuse, sample);
      const codec::LevelImage specular = cpu.decode_linear(*block, codec::Layer::Specular, sample);
      for (size_t v = 0; v < level0.rgb.size(); ++v) level0.rgb[v] += specular.rgb[v];
      Image image(int(level0.width), int(level0.height));
      for (uint32_t y = 0; y < level0.height; ++y)
        for (uint32_t x = 0; x < level0.width; ++x)
          image.at(int(x), int(y)) = glm::vec4(level0.at(x, y, 0), level0.at(x, y, 1), level0.at(x, y, 2), 1.0f);
      const std::vector<Image> expected = gpu::build_used_region_mips(image, b.chart.used_width, b.chart.used_height);

      // The GPU: the same level images decoded, added, composed and decimated.
      std::array<std::vector<uint32_t>, 2> images;
      std::vector<uint32_t> all;
      for (int layer = 0; layer < 2; ++layer) {
        const codec::LayerPyramid& pyramid = b.layers[size_t(layer)];
        std::vector<uint32_t> leaf(sample.size());
        for (size_t d = 0; d < sample.size(); ++d) leaf[d] = sample[d] - b.first[d];
        for (const codec::PyramidLevel& level : pyramid.levels) {
          images[size_t(layer)].push_back(level.first_image + codec::level_cell(b.count, level.shift, leaf));
          all.push_back(images[size_t(layer)].back());
        }
      }
      decoder.finish_entropy(all);
      std::vector<gpu::Buffer> buffers;
      ObjectTexture texture;
      context().submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
        buffers = decoder.record_decode(cmd, all);
        gpu::barrier_all(cmd);
        TextureSource source;
        size_t next = 0;
        for (int layer = 0; layer < 2; ++layer)
          for (size_t k = 0; k < images[size_t(layer)].size(); ++k)
            source.layers[size_t(layer)].push_back(&buffers[next++]);
        builder.record(cmd, b.chart, std::span(&source, 1), texture);
      });
      ASSERT_EQ(texture.levels, builder.levels_for(b.chart));
      for (uint32_t l = 0; l < texture.levels; ++l) {
        const Image got = texture.image.download_rgba(context(), l);
        float worst = 0, peak = 0;
        for (size_t p = 0; p < got.pixel_count(); ++p)
          for (int c = 0; c < 3; ++c) {
            worst = std::max(worst, std::abs(got.pixels()[p][c] - expected[l].pixels()[p][c]));
            peak = std::max(peak, std::abs(expected[l].pixels()[p][c]));
          }
        // pow on the device is exp2(γ·log2 x): a few ulps of relative error on radiance ≤ peak.
        EXPECT_LE(worst, 1e-5f * std::max(1.0f, peak)) << "object " << o << " sample " << s << " level " << l;
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 4u);
}

// Pyramids deeper than the compose pass reads at once (8 levels per layer) have their finest
// levels pre-summed; the texture is still the plain sum of every level.
TEST_F(PlayerTest, DeepPyramidsAddEveryLevel) {
  codec::BlockChart chart;
  chart.width = 16;
  chart.height = 8;
  chart.used_width = 13;
  chart.used_height = 7;
  const size_t floats = size_t{chart.width} * chart.height * 3;
  const float gamma = 2.2f;
  std::vector<gpu::Buffer> levels;
  std::vector<float> expected_coded(floats, 0.0f);
  for (int l = 0; l < 11; ++l) {
    std::vector<float> v(floats);
    for (size_t i = 0; i < floats; ++i)
      v[i] = (l == 0 ? 0.5f : 0.02f) * std::sin(float(i * (l + 1)) * 0.37f + float(l));
    for (size_t i = 0; i < floats; ++i) expected_coded[i] += v[i];
    levels.emplace_back(context(), floats * sizeof(float), vk::BufferUsageFlagBits::eStorageBuffer | gpu::kTransferBoth,
                        gpu::MemoryUse::DeviceLocal);
    levels.back().upload(context(), std::span<const float>(v));
  }
  TextureBuilder builder(context(), gpu::FilterMode::Bilinear, gamma);
  ObjectTexture texture;
  TextureSource source;
  for (const gpu::Buffer& b : levels) source.layers[1].push_back(&b);  // specular only, 11 levels
  context().submit_and_wait(
      [&](const vk::raii::CommandBuffer& cmd) { builder.record(cmd, chart, std::span(&source, 1), texture); });
  const Image got = texture.image.download_rgba(context(), 0);
  for (uint32_t y = 0; y < chart.height; ++y)
    for (uint32_t x = 0; x < chart.width; ++x) {
      const uint32_t qx = std::min(x, chart.used_width - 1), qy = std::min(y, chart.used_height - 1);
      for (int c = 0; c < 3; ++c) {
        const float coded = expected_coded[(size_t{qy} * chart.width + qx) * 3 + size_t(c)];
        const float linear = std::pow(std::max(coded, 0.0f), gamma);
        EXPECT_NEAR(got.at(int(x), int(y))[c], linear, 1e-5f) << x << "," << y << " channel " << c;
      }
    }
}

TEST_F(PlayerTest, PlayedFramesEqualTheReferenceRasterOfCpuDecodedTextures) {
  // The demo's vase is a reflector: its reflections are played through its maps.
  const auto maps = std::count_if(info().blocks.begin(), info().blocks.end(),
                                  [](const codec::ObjectBlock& b) { return b.is_environment_map(); });
  EXPECT_GE(maps, 2) << "the vase's local and distant maps";
  Player player(context(), content());
  codec::ContentRaster raster(context(), content().scene, content().space, info().filter);
  codec::TextureDecoder cpu(info(), [&](size_t i) { return content().pack.image(i); });
  for (size_t s = 0; s < content().space.sample_count(); ++s) {
    const std::vector<uint32_t> sample = sample_index(s);
    const std::vector<std::optional<codec::ObjectTexture>> textures = codec::decode_textures(cpu, info(), sample);
    const std::vector<uint8_t> expected = codec::display_bytes(raster.render(s, textures), info().gamma);
    const FrameStats stats = player.render(point_of(s));
    EXPECT_EQ(stats.sample, s);
    const std::vector<uint8_t> played = player.read_rgb8();
    ASSERT_EQ(played.size(), expected.size());
    int worst = 0;
    size_t differing = 0, lit = 0;
    for (size_t i = 0; i < played.size(); ++i) {
      const int d = std::abs(int(played[i]) - int(expected[i]));
      worst = std::max(worst, d);
      differing += d != 0;
      lit += expected[i] > 8;
    }
    // Within 1/255: the device and the CPU round a value at a quantization boundary differently.
    EXPECT_LE(worst, 1) << "sample " << s << ": " << differing << " of " << played.size() << " values differ";
    EXPECT_LT(differing, played.size() / 100) << "sample " << s;
    EXPECT_GT(lit, played.size() / 4) << "sample " << s << ": the frame is mostly black";
  }
}

TEST_F(PlayerTest, DisplaySizeFollowsTheSettings) {
  PlayerSettings settings;
  settings.width = 96;
  settings.height = 72;
  Player player(context(), content(), settings);
  player.render(point_of(0));
  EXPECT_EQ(player.read_rgb8().size(), size_t{96} * 72 * 3);
  player.resize(40, 30);
  player.render(point_of(1));
  EXPECT_EQ(player.read_rgb8().size(), size_t{40} * 30 * 3);
  EXPECT_EQ(player.read_linear().width(), 40);
}

// Every level image the trajectory's frames need, counted once.
size_t distinct_images(const PlaybackContent& content, const std::vector<ParameterPoint>& points) {
  const codec::ContentInfo& info = content.pack.info();
  codec::TextureDecoder cpu(info, [&](size_t) { return std::span<const uint8_t>(); });
  std::set<uint32_t> images;
  for (const ParameterPoint& p : points) {
    const std::vector<uint32_t> sample = nearest_sample(p, info.samples);
    for (uint32_t o = 0; o < info.objects.size(); ++o) {
      // The texture's block, and a reflector's maps' blocks.
      std::vector<size_t> blocks;
      if (const std::optional<size_t> block = cpu.block_of(o, sample)) blocks.push_back(*block);
      for (codec::Layer map : {codec::Layer::EnvironmentLocal, codec::Layer::EnvironmentDistant})
        if (const std::optional<size_t> block = cpu.environment_block_of(o, map, sample)) blocks.push_back(*block);
      for (size_t block : blocks) {
        const codec::ObjectBlock& b = info.blocks[block];
        std::vector<uint32_t> leaf(sample.size());
        for (size_t d = 0; d < sample.size(); ++d) leaf[d] = sample[d] - b.first[d];
        for (const auto& pyramid : b.layers)
          for (const codec::PyramidLevel& level : pyramid.levels)
            images.insert(level.first_image + codec::level_cell(b.count, level.shift, leaf));
      }
    }
  }
  return images.size();
}

TEST_F(PlayerTest, NoImageIsDecodedTwiceWhileItLives) {
  // There and back again along the diagonal, twice: with lifetimes longer than the path every
  // image is decoded exactly once, however often the frames need it.
  std::vector<ParameterPoint> path = diagonal_trajectory(info().samples, 6);
  for (int pass = 0; pass < 3; ++pass)
    for (size_t i = 0; i < 6; ++i) path.push_back(path[pass % 2 == 0 ? 5 - i : i]);
  Player player(context(), content());
  size_t decoded = 0, reused = 0;
  for (size_t i = 0; i < path.size(); ++i) {
    const FrameStats s = player.render(path[i], i + 1 < path.size() ? &path[i + 1] : nullptr);
    decoded += s.images_decoded;
    reused += s.images_reused;
  }
  const size_t distinct = distinct_images(content(), path);
  EXPECT_EQ(decoded, distinct);
  EXPECT_EQ(player.cache().counters().decodes, distinct);
  EXPECT_EQ(player.cache().counters().hits, reused);  // one lookup per image and frame
  EXPECT_GT(reused, decoded);
  EXPECT_EQ(player.cache().counters().evicted, 0u);

  // With a one-frame lifetime for every level the same path decodes the leaves again on return.
  PlayerSettings short_lived;
  short_lived.cache.lifetime_frames = 1;
  short_lived.cache.lifetime_growth = 1;
  Player forgetful(context(), content(), short_lived);
  for (const ParameterPoint& p : path) forgetful.render(p);
  EXPECT_GT(forgetful.cache().counters().decodes, distinct);
  EXPECT_GT(forgetful.cache().counters().expired, 0u);
}

TEST_F(PlayerTest, AMemoryBoundEvictsButFramesStayCorrect) {
  // Out and back: the way back needs the images of the way out again.
  std::vector<ParameterPoint> path = diagonal_trajectory(info().samples, 4);
  const std::vector<ParameterPoint> out = path;
  path.insert(path.end(), out.rbegin(), out.rend());
  Player unbounded(context(), content());
  PlayerSettings tight;
  tight.cache.memory_bound = 1;  // nothing survives its frame
  Player bounded(context(), content(), tight);
  for (const ParameterPoint& p : path) {
    unbounded.render(p);
    bounded.render(p);
    EXPECT_EQ(bounded.read_rgb8(), unbounded.read_rgb8());
    EXPECT_LE(bounded.cache().size(), unbounded.cache().size());
  }
  EXPECT_GT(bounded.cache().counters().evicted, 0u);
  EXPECT_GT(bounded.cache().counters().decodes, unbounded.cache().counters().decodes);
}

TEST_F(PlayerTest, BlendAtASampleIsThatSampleAndBetweenSamplesLiesBetween) {
  PlayerSettings settings;
  settings.blend = true;
  Player blended(context(), content(), settings);
  Player nearest(context(), content());
  blended.render(point_of(1));
  nearest.render(point_of(1));
  EXPECT_EQ(blended.read_rgb8(), nearest.read_rgb8());

  // Along the light, at view 1: the camera and so every pixel's footprint stay fixed, and the
  // two light samples lie in one block, so the frame at light 0.25 is the texture mix
  // 0.75·light 0 + 0.25·light 1 drawn through the same linear filters: the linear frame is that
  // mix of the end frames, and each 8-bit pixel the gamma-encoded mix, between the two ends.
  ASSERT_EQ(info().samples, (std::vector<uint32_t>{4, 2}));
  constexpr double kT = 0.25;
  blended.render({1.0, 0.0});
  const Image a_linear = blended.read_linear();
  const std::vector<uint8_t> a = blended.read_rgb8();
  blended.render({1.0, 1.0});
  const Image b_linear = blended.read_linear();
  const std::vector<uint8_t> b = blended.read_rgb8();
  blended.render({1.0, kT});
  const Image m_linear = blended.read_linear();
  const std::vector<uint8_t> m = blended.read_rgb8();
  ASSERT_EQ(m.size(), a_linear.pixel_count() * 3);
  const float gamma = info().gamma;
  double worst_linear = 0;
  int worst_code = 0, outside = 0, moved = 0;
  for (size_t p = 0; p < a_linear.pixel_count(); ++p)
    for (int c = 0; c < 3; ++c) {
      const double mix = (1 - kT) * a_linear.pixels()[p][c] + kT * b_linear.pixels()[p][c];
      worst_linear = std::max(worst_linear, std::abs(double(m_linear.pixels()[p][c]) - mix));
      const size_t i = 3 * p + size_t(c);
      const int expected = int(std::lround(255 * std::pow(std::clamp(mix, 0.0, 1.0), 1.0 / gamma)));
      worst_code = std::max(worst_code, std::abs(int(m[i]) - expected));
      outside += m[i] + 1 < std::min(a[i], b[i]) || m[i] > std::max(a[i], b[i]) + 1;
      moved += std::abs(int(a[i]) - int(b[i])) >= 4;
    }
  std::printf("blend at light %.2f: worst linear deviation %.3g, worst 8-bit deviation %d, %d values moved by >= 4\n",
              kT, worst_linear, worst_code, moved);
  // The light really moves the picture (measured: 3,138 values differ by 4 steps or more
  // between the ends; the fixture is coded at 16:1 since clean gold frames at 48:1 left the two
  // light samples one coarse level, identical), so the mix is not trivially either end.
  EXPECT_GE(moved, 500);
  // Measured: linear deviation 1.3e-7 (float rounding of the weighted texture sum), 8-bit
  // deviation 1; one step allows the device's pow and rounding to fall the other way at a tie.
  EXPECT_LT(worst_linear, 1e-6);
  EXPECT_LE(worst_code, 1);
  EXPECT_EQ(outside, 0) << "8-bit values outside the two end frames (by more than one step)";
}

}  // namespace
}  // namespace rayfold::player
