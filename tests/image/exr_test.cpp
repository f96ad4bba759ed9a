#include "engine/image/exr.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfTileDescription.h>
#include <OpenEXR/ImfTiledOutputFile.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "tests/support/expect_error.h"
#include "tests/support/shared_sample.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace fs = std::filesystem;
namespace {

// Ordinary values of both signs, huge and tiny magnitudes, and the awkward ones: -0, a
// denormal, the largest float.
std::vector<float> random_floats(size_t count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  std::uniform_real_distribution<float> exponent(-30.0f, 30.0f);
  std::vector<float> values(count);
  for (size_t i = 0; i < count; ++i) values[i] = unit(rng) * std::pow(10.0f, exponent(rng));
  if (count >= 4) {
    values[0] = -0.0f;
    values[1] = std::numeric_limits<float>::denorm_min();
    values[2] = std::numeric_limits<float>::max();
    values[3] = -std::numeric_limits<float>::max();
  }
  return values;
}

Image random_image(int width, int height, uint32_t seed) {
  Image image(width, height);
  const std::vector<float> values = random_floats(image.floats().size(), seed);
  std::copy(values.begin(), values.end(), image.floats().begin());
  return image;
}

void expect_bit_exact(const ExrPart& expected, const ExrPart& actual) {
  EXPECT_EQ(actual.name, expected.name);
  ASSERT_EQ(actual.width, expected.width);
  ASSERT_EQ(actual.height, expected.height);
  ASSERT_EQ(actual.channels.size(), expected.channels.size());
  for (const ExrChannel& want : expected.channels) {
    const ExrChannel* got = actual.find_channel(want.name);
    ASSERT_NE(got, nullptr) << want.name;
    ASSERT_EQ(got->pixels.size(), want.pixels.size());
    for (size_t i = 0; i < want.pixels.size(); ++i)
      ASSERT_EQ(std::bit_cast<uint32_t>(got->pixels[i]), std::bit_cast<uint32_t>(want.pixels[i]))
          << want.name << " value " << i;
  }
  EXPECT_EQ(actual.string_attributes, expected.string_attributes);
}

// The layout our renderer writes per object: lighting layers, a mask, a scalar.
ExrPart object_part(const std::string& name, int width, int height, uint32_t seed) {
  ExrPart part;
  part.name = name;
  part.add_layer(name + ".diffuse", random_image(width, height, seed), "RGBA");
  part.add_layer(name + ".specular", random_image(width, height, seed + 1), "RGB");
  part.add_layer(name + ".mask", random_image(width, height, seed + 2), "Y");
  part.add_layer(name + ".coverage", random_image(width, height, seed + 3), "A");
  part.string_attributes["rayfold/object"] = name;
  part.string_attributes["cryptomatte/0123abc/manifest"] = R"({"floor":"7819c83c"})";
  return part;
}

using test::expect_error;

void expect_one_line_bad_input(const Error& e, const fs::path& file) {
  EXPECT_EQ(e.kind(), ErrorKind::BadInput) << e.what();
  ASSERT_TRUE(e.file().has_value()) << e.what();
  EXPECT_EQ(*e.file(), file.string());
  const std::string what = e.what();
  EXPECT_NE(what.find(file.string()), std::string::npos) << what;
  EXPECT_EQ(what.find('\n'), std::string::npos) << what;
}

size_t entries_in(const fs::path& dir) {
  return static_cast<size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

}  // namespace

TEST(Exr, SinglePartMultiLayerRoundTripsBitExact) {
  test::ScratchDir dir;
  ExrFile file;
  ExrPart part = object_part("floor", 19, 11, 10);
  part.add_layer("ball.diffuse", random_image(19, 11, 20), "RGBA");
  part.name.clear();  // a plain single-part file, as Cycles writes
  file.parts.push_back(part);
  for (const ExrCompression compression :
       {ExrCompression::None, ExrCompression::Rle, ExrCompression::Zips, ExrCompression::Zip, ExrCompression::Piz}) {
    write_exr(dir / "layers.exr", file, compression);
    const ExrFile read = read_exr(dir / "layers.exr");
    ASSERT_EQ(read.parts.size(), 1u);
    expect_bit_exact(part, read.parts[0]);
  }
  const ExrPart read = read_exr(dir / "layers.exr").parts[0];
  EXPECT_TRUE(read.has_layer("floor.diffuse"));
  EXPECT_TRUE(read.has_layer("floor"));
  EXPECT_FALSE(read.has_layer("floor.diff"));
  EXPECT_FALSE(read.has_layer("glass"));
  const std::vector<std::string> layers = read.layer_names();
  EXPECT_EQ(layers.size(), 5u);
  EXPECT_NE(std::find(layers.begin(), layers.end(), "ball.diffuse"), layers.end());
}

TEST(Exr, MultiPartRoundTripsBitExact) {
  test::ScratchDir dir;
  ExrFile file;
  file.parts.push_back(object_part("floor", 17, 9, 100));
  file.parts.push_back(object_part("ball", 17, 9, 200));
  file.parts[1].string_attributes["note"] = "a second part";
  write_exr(dir / "parts.exr", file);
  const ExrFile read = read_exr(dir / "parts.exr");
  ASSERT_EQ(read.parts.size(), 2u);
  expect_bit_exact(file.parts[0], read.parts[0]);
  expect_bit_exact(file.parts[1], read.parts[1]);
  EXPECT_EQ(read.part("ball").string_attributes.at("note"), "a second part");
  EXPECT_EQ(read.find_part("glass"), nullptr);
  const Error e = expect_error([&] { (void)read.part("glass"); });
  EXPECT_NE(std::string(e.what()).find("EXR has no part 'glass'"), std::string::npos);
  // OpenEXR requires one display window for all parts, so parts cannot differ in size.
  ExrFile mixed = file;
  mixed.parts[1] = object_part("ball", 6, 13, 300);
  const Error size_error = expect_error([&] { write_exr(dir / "mixed.exr", mixed); });
  EXPECT_NE(std::string(size_error.what()).find("6x13"), std::string::npos) << size_error.what();
  EXPECT_FALSE(fs::exists(dir / "mixed.exr"));
  // A single named part keeps its name too.
  ExrFile single;
  single.parts.push_back(file.parts[1]);
  write_exr(dir / "named.exr", single);
  EXPECT_EQ(read_exr(dir / "named.exr").parts.at(0).name, "ball");
}

TEST(Exr, LayerRgbaRules) {
  ExrPart part;
  Image colour(3, 2);
  for (int i = 0; i < 6; ++i) colour.pixels()[static_cast<size_t>(i)] = glm::vec4(i, 10 + i, 20 + i, 0.5f);
  part.add_layer("ViewLayer.Combined", colour, "RGBA");
  part.add_layer("ViewLayer.DiffCol", colour, "RGB");
  part.add_layer("ViewLayer.CryptoObject00", colour, "rgba");
  part.add_layer("mask", colour, "Y");
  part.add_layer("cov", colour, "A");
  part.add_layer("ViewLayer.Normal", colour, "XYZ");
  EXPECT_EQ(part.width, 3);
  EXPECT_EQ(part.height, 2);
  EXPECT_EQ(part.channel("mask.Y").pixels[4], 4.0f);  // Y takes red
  EXPECT_EQ(part.channel("cov.A").pixels[4], 0.5f);   // A takes alpha

  EXPECT_EQ(part.layer_rgba("ViewLayer.Combined").at(1, 1), glm::vec4(4, 14, 24, 0.5f));
  EXPECT_EQ(part.layer_rgba("ViewLayer.DiffCol").at(1, 1), glm::vec4(4, 14, 24, 1.0f)) << "missing alpha reads 1";
  EXPECT_EQ(part.layer_rgba("ViewLayer.CryptoObject00").at(2, 0), glm::vec4(2, 12, 22, 0.5f));
  EXPECT_EQ(part.layer_rgba("mask").at(2, 1), glm::vec4(5.0f)) << "single channels replicate";
  EXPECT_EQ(part.layer_rgba("cov").at(2, 1), glm::vec4(0.5f));
  EXPECT_EQ(part.layer_rgba("ViewLayer.Normal", "XYZ").at(0, 1), glm::vec4(3, 13, 23, 1.0f));
  EXPECT_EQ(part.layer_rgba("ViewLayer.Combined", "A").at(0, 0), glm::vec4(0.5f));
  EXPECT_EQ(part.layer_rgba("ViewLayer.Combined", "BGRA").at(1, 0), glm::vec4(21, 11, 1, 0.5f));

  Error e = expect_error([&] { (void)part.layer_rgba("ViewLayer.Emit"); });
  EXPECT_EQ(e.kind(), ErrorKind::BadInput);
  EXPECT_STREQ(e.what(), "EXR has no channel 'ViewLayer.Emit.R'");
  e = expect_error([&] { (void)part.layer_rgba("ViewLayer.DiffCol", "RGBA"); });
  EXPECT_STREQ(e.what(), "EXR has no channel 'ViewLayer.DiffCol.A'");
  e = expect_error([&] { (void)part.layer_rgba("ViewLayer.Normal"); });
  EXPECT_NE(std::string(e.what()).find("X, Y, Z"), std::string::npos) << e.what();
  EXPECT_THROW(part.add_layer("mask", colour, "Y"), Error) << "names are never silently replaced";
  EXPECT_THROW(part.add_layer("small", Image(2, 2), "Y"), Error) << "sizes must match";

  part.name = "floor";
  e = expect_error([&] { (void)part.channel("x.R"); });
  EXPECT_STREQ(e.what(), "EXR has no channel 'x.R' in part 'floor'");
}

TEST(Exr, RgbaConveniences) {
  test::ScratchDir dir;
  const Image image = random_image(9, 4, 7);
  write_exr_rgba(dir / "rgba.exr", image);
  const Image read = read_exr_rgba(dir / "rgba.exr");
  ASSERT_EQ(read.width(), 9);
  for (size_t i = 0; i < image.floats().size(); ++i)
    ASSERT_EQ(std::bit_cast<uint32_t>(read.floats()[i]), std::bit_cast<uint32_t>(image.floats()[i]));
  const ExrFile file = read_exr(dir / "rgba.exr");
  EXPECT_NE(file.parts[0].find_channel("A"), nullptr);
  const Error e = expect_error([&] { (void)read_exr_rgba(dir / "rgba.exr", "beauty"); });
  EXPECT_EQ(*e.file(), (dir / "rgba.exr").string());
}

TEST(Exr, HalfUintAndDataWindowsBecomeDisplaySizedFloat) {
  test::ScratchDir dir;
  // Display 8x5, data window (2,1)-(5,3): a 4x3 block inside, the rest reads as 0.
  Imf::Header header(8, 5);
  header.dataWindow() = Imath::Box2i(Imath::V2i(2, 1), Imath::V2i(5, 3));
  header.channels().insert("Y", Imf::Channel(Imf::HALF));
  header.channels().insert("id", Imf::Channel(Imf::UINT));
  std::vector<Imath::half> half_values(12);
  std::vector<uint32_t> ids(12);
  for (int i = 0; i < 12; ++i) {
    half_values[static_cast<size_t>(i)] = Imath::half(0.25f * static_cast<float>(i) - 1.0f);  // exact in half
    ids[static_cast<size_t>(i)] = 1000u + static_cast<uint32_t>(i);
  }
  {
    Imf::OutputFile out((dir / "window.exr").c_str(), header);
    Imf::FrameBuffer fb;
    fb.insert("Y", Imf::Slice::Make(Imf::HALF, half_values.data(), header.dataWindow()));
    fb.insert("id", Imf::Slice::Make(Imf::UINT, ids.data(), header.dataWindow()));
    out.setFrameBuffer(fb);
    out.writePixels(3);
  }
  const ExrPart part = read_exr(dir / "window.exr").parts.at(0);
  ASSERT_EQ(part.width, 8);
  ASSERT_EQ(part.height, 5);
  const ExrChannel& y = part.channel("Y");
  const ExrChannel& id = part.channel("id");
  for (int py = 0; py < 5; ++py) {
    for (int px = 0; px < 8; ++px) {
      const size_t i = static_cast<size_t>(py * 8 + px);
      const bool inside = px >= 2 && px <= 5 && py >= 1 && py <= 3;
      const int k = (py - 1) * 4 + (px - 2);
      EXPECT_EQ(y.pixels[i], inside ? 0.25f * static_cast<float>(k) - 1.0f : 0.0f) << px << "," << py;
      EXPECT_EQ(id.pixels[i], inside ? 1000.0f + static_cast<float>(k) : 0.0f) << px << "," << py;
    }
  }
  EXPECT_EQ(part.layer_rgba("", "Y").at(2, 1), glm::vec4(-1.0f)) << "the unprefixed channel Y, replicated";

  // A data window reaching outside the display window is cropped to it.
  Imf::Header wide(3, 2);
  wide.dataWindow() = Imath::Box2i(Imath::V2i(-1, -1), Imath::V2i(3, 2));  // 5x4
  wide.channels().insert("R", Imf::Channel(Imf::FLOAT));
  std::vector<float> values(20);
  for (int i = 0; i < 20; ++i) values[static_cast<size_t>(i)] = static_cast<float>(i);
  {
    Imf::OutputFile out((dir / "wide.exr").c_str(), wide);
    Imf::FrameBuffer fb;
    fb.insert("R", Imf::Slice::Make(Imf::FLOAT, values.data(), wide.dataWindow()));
    out.setFrameBuffer(fb);
    out.writePixels(4);
  }
  const ExrPart cropped = read_exr(dir / "wide.exr").parts.at(0);
  ASSERT_EQ(cropped.width, 3);
  ASSERT_EQ(cropped.height, 2);
  // Display pixel (x, y) is data pixel (x + 1, y + 1) in a 5-wide buffer.
  EXPECT_EQ(cropped.channel("R").pixels, (std::vector<float>{6, 7, 8, 11, 12, 13}));
}

TEST(Exr, TiledFilesRead) {
  test::ScratchDir dir;
  Imf::Header header(20, 10);
  header.setTileDescription(Imf::TileDescription(8, 8, Imf::ONE_LEVEL));
  header.channels().insert("G", Imf::Channel(Imf::FLOAT));
  std::vector<float> values = random_floats(200, 5);
  {
    Imf::TiledOutputFile out((dir / "tiled.exr").c_str(), header);
    Imf::FrameBuffer fb;
    fb.insert("G", Imf::Slice::Make(Imf::FLOAT, values.data(), header.dataWindow()));
    out.setFrameBuffer(fb);
    out.writeTiles(0, out.numXTiles() - 1, 0, out.numYTiles() - 1);
  }
  const ExrPart part = read_exr(dir / "tiled.exr").parts.at(0);
  EXPECT_EQ(part.channel("G").pixels, values);
}

TEST(Exr, MissingGarbageAndTruncatedFilesAreBadInput) {
  test::ScratchDir dir;
  expect_one_line_bad_input(expect_error([&] { (void)read_exr(dir / "missing.exr"); }), dir / "missing.exr");

  write_text_file_atomic(dir / "garbage.exr", std::string(5000, 'x'));
  expect_one_line_bad_input(expect_error([&] { (void)read_exr(dir / "garbage.exr"); }), dir / "garbage.exr");

  // Our own file, cut in half and cut inside the header.
  ExrFile file;
  file.parts.push_back(object_part("floor", 64, 48, 1));
  write_exr(dir / "whole.exr", file, ExrCompression::None);
  const std::vector<std::byte> bytes = read_file(dir / "whole.exr");
  for (const size_t keep : {bytes.size() / 2, size_t{40}}) {
    SCOPED_TRACE(keep);
    write_file_atomic(dir / "cut.exr", std::span(bytes).first(keep));
    expect_one_line_bad_input(expect_error([&] { (void)read_exr(dir / "cut.exr"); }), dir / "cut.exr");
  }

  // Flipped bytes in the pixel data of a compressed file: zlib notices. (EXR has no checksums,
  // and incompressible chunks are stored raw, so only compressed data can be checked at all.)
  ExrPart smooth;
  Image gradient(64, 48);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) gradient.at(x, y) = glm::vec4(x / 64.0f, y / 48.0f, 0.5f, 1.0f);
  smooth.add_layer("", gradient, "RGBA");
  file.parts = {smooth};
  write_exr(dir / "whole.exr", file, ExrCompression::Zip);
  std::vector<std::byte> corrupt = read_file(dir / "whole.exr");
  for (size_t i = corrupt.size() / 2; i < corrupt.size() / 2 + 64; ++i) corrupt[i] ^= std::byte{0x5a};
  write_file_atomic(dir / "corrupt.exr", corrupt);
  expect_one_line_bad_input(expect_error([&] { (void)read_exr(dir / "corrupt.exr"); }), dir / "corrupt.exr");
}

TEST(Exr, TruncatedCyclesSampleIsBadInput) {
  const fs::path sample = test::shared_dir() / "samples/cycles-cornell/sample_0000.exr";
  RAYFOLD_NEED_SHARED_SAMPLE(sample);
  test::ScratchDir dir;
  const std::vector<std::byte> bytes = read_file(sample);
  write_file_atomic(dir / "half.exr", std::span(bytes).first(bytes.size() / 2));
  expect_one_line_bad_input(expect_error([&] { (void)read_exr(dir / "half.exr"); }), dir / "half.exr");
}

TEST(Exr, NonFiniteValuesAreRefusedByDefault) {
  test::ScratchDir dir;
  for (const float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                          -std::numeric_limits<float>::infinity()}) {
    ExrFile file;
    file.parts.push_back(object_part("floor", 8, 6, 3));
    file.parts[0].find_channel("floor.mask.Y")->pixels[2 * 8 + 5] = bad;  // pixel (5, 2)
    write_exr(dir / "bad.exr", file);
    const Error e = expect_error([&] { (void)read_exr(dir / "bad.exr"); });
    expect_one_line_bad_input(e, dir / "bad.exr");
    const std::string what = e.what();
    EXPECT_NE(what.find("non-finite"), std::string::npos) << what;
    EXPECT_NE(what.find("'floor.mask.Y'"), std::string::npos) << what;
    EXPECT_NE(what.find("(5, 2)"), std::string::npos) << what;

    const ExrFile allowed = read_exr(dir / "bad.exr", ExrReadOptions{.allow_non_finite = true});
    const float v = allowed.parts[0].channel("floor.mask.Y").pixels[2 * 8 + 5];
    EXPECT_EQ(std::isnan(v), std::isnan(bad));
    if (!std::isnan(bad)) {
      EXPECT_EQ(v, bad);
    }
  }
}

TEST(Exr, FailedWritesLeaveNothingBehind) {
  test::ScratchDir dir;
  ExrFile bad;
  bad.parts.push_back(object_part("floor", 8, 6, 3));
  bad.parts[0].channels[0].pixels.pop_back();  // one value short
  const Error e = expect_error([&] { write_exr(dir / "out.exr", bad); });
  EXPECT_EQ(e.kind(), ErrorKind::Internal);
  EXPECT_EQ(*e.file(), (dir / "out.exr").string());
  EXPECT_FALSE(fs::exists(dir / "out.exr"));
  EXPECT_EQ(entries_in(dir.path()), 0u);

  // A failed write over an existing file leaves the old file whole.
  ExrFile good;
  good.parts.push_back(object_part("floor", 8, 6, 4));
  write_exr(dir / "out.exr", good);
  EXPECT_THROW(write_exr(dir / "out.exr", bad), Error);
  expect_bit_exact(good.parts[0], read_exr(dir / "out.exr").parts.at(0));
  EXPECT_EQ(entries_in(dir.path()), 1u);

  // Multi-part files need distinct, non-empty part names; reserved attributes are refused.
  ExrFile unnamed;
  unnamed.parts.push_back(object_part("floor", 4, 4, 5));
  unnamed.parts.push_back(object_part("floor", 4, 4, 6));
  EXPECT_THROW(write_exr(dir / "twice.exr", unnamed), Error);
  unnamed.parts[1].name.clear();
  EXPECT_THROW(write_exr(dir / "twice.exr", unnamed), Error);
  ExrFile reserved;
  reserved.parts.push_back(object_part("floor", 4, 4, 7));
  reserved.parts[0].string_attributes["compression"] = "none";
  EXPECT_THROW(write_exr(dir / "reserved.exr", reserved), Error);

  // The file is written completely, then cannot be moved into place: the temporary goes.
  fs::create_directories(dir / "taken.exr");
  EXPECT_THROW(write_exr(dir / "taken.exr", good), Error);
  EXPECT_TRUE(fs::is_directory(dir / "taken.exr"));
  EXPECT_EQ(entries_in(dir.path()), 2u) << "out.exr and taken.exr/ only";
}

}  // namespace rayfold
