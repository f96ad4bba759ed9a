#include "engine/image/exr_mipmap.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfTileDescription.h>
#include <OpenEXR/ImfTiledInputFile.h>
#include <OpenEXR/ImfTiledOutputFile.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/image/exr.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace fs = std::filesystem;
namespace {

// A chain from width×height down to 1×1 of random values over many magnitudes and both signs,
// with -0 and a denormal: bit-exactness must hold for the awkward floats too.
MipmapExr random_chain(int width, int height, uint32_t seed, bool random_alpha) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f), exponent(-30.0f, 30.0f);
  MipmapExr texture;
  for (int l = 0;; ++l) {
    Image& level = texture.levels.emplace_back(std::max(1, width >> l), std::max(1, height >> l));
    for (glm::vec4& p : level.pixels()) {
      for (int c = 0; c < 3; ++c) p[c] = unit(rng) * std::pow(10.0f, exponent(rng));
      p.w = random_alpha ? unit(rng) : 1.0f;
    }
    if (level.width() == 1 && level.height() == 1) break;
  }
  texture.levels[0].at(0, 0).x = -0.0f;
  texture.levels[0].at(0, 0).y = std::numeric_limits<float>::denorm_min();
  return texture;
}

void expect_bit_exact(const MipmapExr& expected, const MipmapExr& actual) {
  ASSERT_EQ(actual.levels.size(), expected.levels.size());
  for (size_t l = 0; l < expected.levels.size(); ++l) {
    SCOPED_TRACE("level " + std::to_string(l));
    const Image &want = expected.levels[l], &got = actual.levels[l];
    ASSERT_EQ(got.width(), want.width());
    ASSERT_EQ(got.height(), want.height());
    for (size_t i = 0; i < want.floats().size(); ++i)
      ASSERT_EQ(std::bit_cast<uint32_t>(got.floats()[i]), std::bit_cast<uint32_t>(want.floats()[i])) << "float " << i;
  }
  EXPECT_EQ(actual.attributes, expected.attributes);
}

using test::expect_error;

void expect_bad_input_naming(const Error& e, const fs::path& file) {
  EXPECT_EQ(e.kind(), ErrorKind::BadInput) << e.what();
  ASSERT_TRUE(e.file().has_value()) << e.what();
  EXPECT_EQ(*e.file(), file.string());
  EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
}

TEST(MipmapExr, SquareishChainRoundTripsBitExact) {
  test::ScratchDir dir;
  const MipmapExr texture = random_chain(64, 32, 1, false);
  ASSERT_EQ(texture.levels.size(), 7u);  // 64x32 … 2x1, 1x1
  write_mipmap_exr(dir / "t.exr", texture);
  expect_bit_exact(texture, read_mipmap_exr(dir / "t.exr"));

  // What is on disk is what the format promises: tiled, MIP-mapped, rounding down, RGB only.
  Imf::TiledInputFile file((dir / "t.exr").c_str());
  EXPECT_EQ(file.header().tileDescription().mode, Imf::MIPMAP_LEVELS);
  EXPECT_EQ(file.header().tileDescription().roundingMode, Imf::ROUND_DOWN);
  EXPECT_EQ(file.numLevels(), 7);
  EXPECT_TRUE(file.header().channels().findChannel("B"));
  EXPECT_FALSE(file.header().channels().findChannel("A"));
  // Written without alpha, alpha reads as 1.
  for (const Image& level : read_mipmap_exr(dir / "t.exr").levels)
    for (const glm::vec4& p : level.pixels()) ASSERT_EQ(p.w, 1.0f);
}

TEST(MipmapExr, NonSquareChainWithAttributesRoundTrips) {
  test::ScratchDir dir;
  MipmapExr texture = random_chain(8, 2, 2, false);
  ASSERT_EQ(texture.levels.size(), 4u);  // 8x2, 4x1, 2x1, 1x1
  texture.attributes = {{"object", "floor"}, {"filter", "trilinear"}, {"chart/uv_to_texture", "[1,0,0,1,0,0]"}};
  write_mipmap_exr(dir / "t.exr", texture);
  expect_bit_exact(texture, read_mipmap_exr(dir / "t.exr"));
  Imf::TiledInputFile file((dir / "t.exr").c_str());
  EXPECT_NE(file.header().findTypedAttribute<Imf::StringAttribute>("rayfold/object"), nullptr);
}

TEST(MipmapExr, AlphaRoundTrips) {
  test::ScratchDir dir;
  const MipmapExr texture = random_chain(16, 16, 3, true);
  write_mipmap_exr(dir / "t.exr", texture, /*write_alpha=*/true);
  expect_bit_exact(texture, read_mipmap_exr(dir / "t.exr"));
}

TEST(MipmapExr, TruncatedFileIsBadInputNamingIt) {
  test::ScratchDir dir;
  write_mipmap_exr(dir / "whole.exr", random_chain(64, 32, 4, true), true);
  const std::vector<std::byte> bytes = read_file(dir / "whole.exr");
  write_file_atomic(dir / "cut.exr", std::span(bytes).first(bytes.size() / 2));
  const Error e = expect_error([&] { (void)read_mipmap_exr(dir / "cut.exr"); });
  expect_bad_input_naming(e, dir / "cut.exr");
  RecordProperty("message", e.what());
  expect_bad_input_naming(expect_error([&] { (void)read_mipmap_exr(dir / "missing.exr"); }), dir / "missing.exr");
}

TEST(MipmapExr, PlainScanlineFileIsRefused) {
  test::ScratchDir dir;
  write_exr_rgba(dir / "flat.exr", Image(8, 8, glm::vec4(0.5f)));
  const Error e = expect_error([&] { (void)read_mipmap_exr(dir / "flat.exr"); });
  expect_bad_input_naming(e, dir / "flat.exr");
  EXPECT_NE(std::string(e.what()).find("not a tiled EXR"), std::string::npos) << e.what();
}

// A 4x4 MIP-mapped file with the given channels, every value `value`, written by OpenEXR
// directly: files our writer never makes.
void write_foreign_chain(const fs::path& path, const std::vector<std::string>& channels, float value) {
  Imf::Header header(4, 4);
  header.setTileDescription(Imf::TileDescription(4, 4, Imf::MIPMAP_LEVELS, Imf::ROUND_DOWN));
  for (const std::string& c : channels) header.channels().insert(c, Imf::Channel(Imf::FLOAT));
  Imf::TiledOutputFile out(path.c_str(), header);
  std::vector<float> values(16, value);
  for (int l = 0; l < out.numLevels(); ++l) {
    Imf::FrameBuffer fb;
    for (const std::string& c : channels)
      fb.insert(c, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(values.data()), sizeof(float),
                              sizeof(float) * static_cast<size_t>(out.levelWidth(l))));
    out.setFrameBuffer(fb);
    out.writeTiles(0, out.numXTiles(l) - 1, 0, out.numYTiles(l) - 1, l);
  }
}

TEST(MipmapExr, MissingColourChannelsAndNonFiniteValuesAreBadInputWhenReading) {
  test::ScratchDir dir;
  write_foreign_chain(dir / "rg.exr", {"R", "G"}, 0.5f);
  Error e = expect_error([&] { (void)read_mipmap_exr(dir / "rg.exr"); });
  expect_bad_input_naming(e, dir / "rg.exr");
  EXPECT_NE(std::string(e.what()).find("no channel 'B'"), std::string::npos) << e.what();
  write_foreign_chain(dir / "inf.exr", {"R", "G", "B"}, std::numeric_limits<float>::infinity());
  e = expect_error([&] { (void)read_mipmap_exr(dir / "inf.exr"); });
  expect_bad_input_naming(e, dir / "inf.exr");
  EXPECT_NE(std::string(e.what()).find("non-finite"), std::string::npos) << e.what();
}

TEST(MipmapExr, NonFiniteValuesAreRefusedWhenWriting) {
  test::ScratchDir dir;
  MipmapExr texture = random_chain(8, 8, 5, false);
  texture.levels[2].at(1, 0).z = std::numeric_limits<float>::quiet_NaN();
  const Error e = expect_error([&] { write_mipmap_exr(dir / "nan.exr", texture); });
  EXPECT_EQ(e.kind(), ErrorKind::Internal) << e.what();
  EXPECT_NE(std::string(e.what()).find("MIP level 2"), std::string::npos) << e.what();
  EXPECT_FALSE(fs::exists(dir / "nan.exr"));
  EXPECT_TRUE(fs::is_empty(dir.path())) << "no temporary left behind";
}

TEST(MipmapExr, WrongLevelSizesAreRefusedWhenWriting) {
  test::ScratchDir dir;
  MipmapExr texture = random_chain(8, 8, 6, false);
  texture.levels[1] = Image(3, 4);
  EXPECT_EQ(expect_error([&] { write_mipmap_exr(dir / "t.exr", texture); }).kind(), ErrorKind::Internal);
  texture = random_chain(8, 8, 6, false);
  texture.levels.pop_back();  // stops at 2x2
  EXPECT_EQ(expect_error([&] { write_mipmap_exr(dir / "t.exr", texture); }).kind(), ErrorKind::Internal);
  EXPECT_EQ(expect_error([&] { write_mipmap_exr(dir / "t.exr", MipmapExr{}); }).kind(), ErrorKind::Internal);
}

}  // namespace
}  // namespace rayfold
