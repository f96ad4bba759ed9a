// gold.exr (docs/layers.md): what is written is read back bit for bit, and every way a file can
// be wrong is refused with one line that names it.

#include <bit>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "engine/core/error.h"
#include "engine/image/exr.h"
#include "engine/trace/gold_layers.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {
namespace fs = std::filesystem;

Image random_image(int width, int height, std::mt19937& rng, bool alpha) {
  std::uniform_real_distribution<float> value(-0.5f, 4.0f);
  Image image(width, height);
  for (glm::vec4& p : image.pixels()) p = glm::vec4(value(rng), value(rng), value(rng), alpha ? value(rng) : 1.0f);
  // Values a lossy or converting path would change: signed zero, a denormal, the largest float.
  image.at(0, 0) = glm::vec4(-0.0f, 1e-40f, std::numeric_limits<float>::max(), alpha ? -0.0f : 1.0f);
  return image;
}

Image random_coverage(int width, int height, std::mt19937& rng) {
  std::uniform_real_distribution<float> value(0.0f, 1.0f);
  Image image(width, height);
  for (glm::vec4& p : image.pixels()) p = glm::vec4(value(rng));
  return image;
}

GoldLayers make_layers(int width = 13, int height = 7) {
  std::mt19937 rng(42);
  GoldLayers layers;
  layers.width = width;
  layers.height = height;
  layers.combined = random_image(width, height, rng, true);
  layers.background = random_image(width, height, rng, false);
  // A dotted name (a mesh's second primitive) must survive: channel names are never split.
  for (const char* name : {"floor", "ball.1", "combined"})
    layers.objects.push_back({name, random_coverage(width, height, rng), random_image(width, height, rng, false),
                              random_image(width, height, rng, false)});
  layers.attributes = {{"renderer", "test"}, {"key", "0123abcd"}};
  return layers;
}

// make_layers with reflection layers for "ball.1" (version 2); `local`: with the local split.
GoldLayers make_reflecting_layers(bool local = true) {
  GoldLayers layers = make_layers();
  std::mt19937 rng(7);
  ReflectionLayers r;
  r.object = "ball.1";
  r.fresnel = random_image(layers.width, layers.height, rng, false);
  if (local) r.local = random_image(layers.width, layers.height, rng, true);
  r.distant = random_image(layers.width, layers.height, rng, false);
  layers.reflections.push_back(std::move(r));
  return layers;
}

void expect_bits_equal(const Image& a, const Image& b, const std::string& what) {
  ASSERT_EQ(a.width(), b.width()) << what;
  ASSERT_EQ(a.height(), b.height()) << what;
  const auto fa = a.floats(), fb = b.floats();
  for (size_t i = 0; i < fa.size(); ++i)
    ASSERT_EQ(std::bit_cast<uint32_t>(fa[i]), std::bit_cast<uint32_t>(fb[i])) << what << " float " << i;
}

// Runs `read`, which must throw a one-line BadInput naming the file and containing `needle`.
void expect_bad_input(const std::function<void()>& read, const fs::path& file, const std::string& needle) {
  try {
    read();
    ADD_FAILURE() << "no error; expected one containing '" << needle << "'";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_EQ(e.kind(), ErrorKind::BadInput) << message;
    EXPECT_NE(message.find(needle), std::string::npos) << message;
    EXPECT_NE(message.find(file.string()), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

// Writes layers, lets `edit` change the raw EXR, and writes it back as `name`.
fs::path edited_copy(const test::ScratchDir& dir, const std::string& name, const std::function<void(ExrPart&)>& edit,
                     const GoldLayers& layers = make_layers()) {
  write_gold_layers(dir / "original.exr", layers);
  ExrFile file = read_exr(dir / "original.exr");
  edit(file.parts.at(0));
  write_exr(dir / name, file);
  return dir / name;
}

void remove_channel(ExrPart& part, const std::string& name) {
  std::erase_if(part.channels, [&](const ExrChannel& c) { return c.name == name; });
}

}  // namespace

TEST(GoldLayers, RoundTripIsBitExact) {
  test::ScratchDir dir;
  const GoldLayers written = make_layers();
  write_gold_layers(dir / "gold.exr", written);
  const GoldLayers read = read_gold_layers(dir / "gold.exr");

  EXPECT_EQ(read.width, written.width);
  EXPECT_EQ(read.height, written.height);
  EXPECT_EQ(read.attributes, written.attributes);
  expect_bits_equal(read.combined, written.combined, "combined");
  expect_bits_equal(read.background, written.background, "background");
  ASSERT_EQ(read.objects.size(), written.objects.size());
  for (size_t o = 0; o < written.objects.size(); ++o) {
    EXPECT_EQ(read.objects[o].name, written.objects[o].name) << "object order is the file's list order";
    expect_bits_equal(read.objects[o].coverage, written.objects[o].coverage, written.objects[o].name + ".coverage");
    expect_bits_equal(read.objects[o].diffuse, written.objects[o].diffuse, written.objects[o].name + ".diffuse");
    expect_bits_equal(read.objects[o].specular, written.objects[o].specular, written.objects[o].name + ".specular");
  }
}

TEST(GoldLayers, FileHasTheDocumentedChannelsAndAttributes) {
  test::ScratchDir dir;
  write_gold_layers(dir / "gold.exr", make_layers());
  const ExrFile file = read_exr(dir / "gold.exr");
  ASSERT_EQ(file.parts.size(), 1u);
  const ExrPart& part = file.parts[0];
  EXPECT_EQ(part.channels.size(), 4u + 3u + 3u * 7u);
  for (const char* channel :
       {"combined.A", "background.B", "floor.coverage.Y", "ball.1.diffuse.G", "combined.specular.R"})
    EXPECT_NE(part.find_channel(channel), nullptr) << channel;
  EXPECT_EQ(part.string_attributes.at("rayfold/layers_version"), "1");
  EXPECT_EQ(part.string_attributes.at("rayfold/objects"), R"(["floor","ball.1","combined"])");
  EXPECT_EQ(part.string_attributes.at("rayfold/renderer"), "test");
  EXPECT_EQ(part.string_attributes.at("rayfold/checksum").size(), 32u);
}

TEST(GoldLayers, FindsObjectsByName) {
  const GoldLayers layers = make_layers();
  ASSERT_NE(layers.find("ball.1"), nullptr);
  EXPECT_EQ(layers.find("ball.1")->name, "ball.1");
  EXPECT_EQ(layers.find("ball"), nullptr);
}

TEST(GoldLayers, ReaderRefusesMalformedFiles) {
  test::ScratchDir dir;
  const auto read = [](const fs::path& p) { return [p] { read_gold_layers(p); }; };

  fs::path p = edited_copy(dir, "missing.exr", [](ExrPart& part) { remove_channel(part, "ball.1.specular.G"); });
  expect_bad_input(read(p), p, "gold layers have no channel 'ball.1.specular.G'");

  p = edited_copy(dir, "version.exr", [](ExrPart& part) { part.string_attributes["rayfold/layers_version"] = "3"; });
  expect_bad_input(read(p), p, "unsupported gold-layers version '3' (this reader knows versions 1 and 2)");

  p = edited_copy(dir, "unlisted-reflectors.exr",
                  [](ExrPart& part) { part.string_attributes["rayfold/layers_version"] = "2"; });
  expect_bad_input(read(p), p, "gold layers version 2 have no 'rayfold/reflectors' attribute");

  p = edited_copy(dir, "unversioned.exr",
                  [](ExrPart& part) { part.string_attributes.erase("rayfold/layers_version"); });
  expect_bad_input(read(p), p, "not a gold-layers file");

  p = edited_copy(dir, "corrupt.exr", [](ExrPart& part) { part.find_channel("floor.diffuse.R")->pixels[5] += 1.0f; });
  expect_bad_input(read(p), p, "checksum");

  p = edited_copy(dir, "stray.exr", [](ExrPart& part) { part.add_layer("extra", Image(13, 7), "Y"); });
  expect_bad_input(read(p), p, "channel 'extra.Y', which belongs to no listed layer");

  p = edited_copy(dir, "unlisted.exr",
                  [](ExrPart& part) { part.string_attributes["rayfold/objects"] = R"(["floor","combined"])"; });
  expect_bad_input(read(p), p, "channel 'ball.1.coverage.Y', which belongs to no listed layer");

  p = edited_copy(dir, "objects.exr", [](ExrPart& part) { part.string_attributes["rayfold/objects"] = "{floor"; });
  expect_bad_input(read(p), p, "'rayfold/objects' must be a JSON array of names");

  p = edited_copy(dir, "twice.exr",
                  [](ExrPart& part) { part.string_attributes["rayfold/objects"] = R"(["floor","floor"])"; });
  expect_bad_input(read(p), p, "list object 'floor' twice");

  p = dir / "plain.exr";
  write_exr_rgba(p, Image(4, 4));
  expect_bad_input(read(p), p, "not a gold-layers file");

  p = dir / "absent.exr";
  expect_bad_input(read(p), p, "absent.exr");
}

TEST(GoldLayers, ReflectionLayersRoundTripAsVersion2) {
  test::ScratchDir dir;
  for (const bool local : {true, false}) {
    const GoldLayers written = make_reflecting_layers(local);
    write_gold_layers(dir / "gold.exr", written);
    const ExrFile file = read_exr(dir / "gold.exr");
    const ExrPart& part = file.parts.at(0);
    EXPECT_EQ(part.string_attributes.at("rayfold/layers_version"), "2");
    EXPECT_EQ(part.string_attributes.at("rayfold/reflectors"), R"(["ball.1"])");
    EXPECT_EQ(part.string_attributes.at("rayfold/reflection_split"), local ? "local+distant" : "distant");
    EXPECT_EQ(part.channels.size(), 4u + 3u + 3u * 7u + 3u + 3u + (local ? 4u : 0u));

    const GoldLayers read = read_gold_layers(dir / "gold.exr");
    ASSERT_EQ(read.reflections.size(), 1u);
    const ReflectionLayers* r = read.find_reflection("ball.1");
    ASSERT_NE(r, nullptr);
    EXPECT_EQ(read.find_reflection("floor"), nullptr);
    expect_bits_equal(r->fresnel, written.reflections[0].fresnel, "fresnel");
    expect_bits_equal(r->distant, written.reflections[0].distant, "distant");
    EXPECT_EQ(r->local.empty(), !local);
    if (local) expect_bits_equal(r->local, written.reflections[0].local, "local");
    expect_bits_equal(read.objects[1].specular, written.objects[1].specular, "specular");
  }
}

TEST(GoldLayers, ReaderRefusesMalformedVersion2Files) {
  test::ScratchDir dir;
  const auto read = [](const fs::path& p) { return [p] { read_gold_layers(p); }; };
  const GoldLayers layers = make_reflecting_layers();

  fs::path p = edited_copy(
      dir, "missing.exr", [](ExrPart& part) { remove_channel(part, "ball.1.local.A"); }, layers);
  expect_bad_input(read(p), p, "gold layers have no channel 'ball.1.local.A'");

  p = edited_copy(
      dir, "missing-fresnel.exr", [](ExrPart& part) { remove_channel(part, "ball.1.fresnel.B"); }, layers);
  expect_bad_input(read(p), p, "gold layers have no channel 'ball.1.fresnel.B'");

  p = edited_copy(
      dir, "split.exr", [](ExrPart& part) { part.string_attributes["rayfold/reflection_split"] = "distant"; }, layers);
  expect_bad_input(read(p), p, "channel 'ball.1.local.A', which belongs to no listed layer");

  p = edited_copy(
      dir, "stranger.exr",
      [](ExrPart& part) { part.string_attributes["rayfold/reflectors"] = R"(["ball.1","teapot"])"; }, layers);
  expect_bad_input(read(p), p, "reflector 'teapot', which is no listed object");

  p = edited_copy(
      dir, "version1.exr", [](ExrPart& part) { part.string_attributes["rayfold/layers_version"] = "1"; }, layers);
  expect_bad_input(read(p), p, "gold layers version 1 cannot have reflection layers");
}

TEST(GoldLayers, WriterRefusesInconsistentLayers) {
  test::ScratchDir dir;
  GoldLayers layers = make_layers();
  layers.objects[1].diffuse = Image(12, 7);
  EXPECT_THROW(write_gold_layers(dir / "gold.exr", layers), Error);
  layers = make_layers();
  layers.objects[0].specular.at(3, 2).g = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(write_gold_layers(dir / "gold.exr", layers), Error);
  layers = make_layers();
  layers.objects[2].name = "floor";
  EXPECT_THROW(write_gold_layers(dir / "gold.exr", layers), Error);
  layers = make_reflecting_layers();
  layers.reflections[0].object = "ball";
  EXPECT_THROW(write_gold_layers(dir / "gold.exr", layers), Error);
  layers = make_reflecting_layers();
  layers.reflections.push_back(layers.reflections[0]);
  layers.reflections[1].object = "floor";
  layers.reflections[1].local = Image();
  EXPECT_THROW(write_gold_layers(dir / "gold.exr", layers), Error) << "every reflector has a local layer or none";
  EXPECT_FALSE(fs::exists(dir / "gold.exr")) << "a refused write leaves no file";
}

}  // namespace rayfold
