// Tests of the .rfpack container: exact round trips, deterministic output, refusal of every
// single-byte corruption and truncation, future versions, failed writes, and check_consistency.

#include <xxhash.h>

#include <array>
#include <bit>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <set>
#include <span>

#include <gtest/gtest.h>

#include <fmt/format.h>

#include "engine/codec/cube_atlas.h"
#include "engine/codec/rfpack.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "tests/support/expect_error.h"
#include "tests/support/test_paths.h"

namespace rayfold::codec {
namespace {

using test::expect_error;
using test::ScratchDir;
namespace fs = std::filesystem;

// Layout facts from docs/rfpack.md that the tests patch.
constexpr size_t kVersionOffset = 8, kTableChecksumOffset = 40, kHeaderChecksumOffset = 56, kEntrySize = 32;

std::vector<uint8_t> random_bytes(std::mt19937& rng, size_t n) {
  std::vector<uint8_t> v(n);
  for (uint8_t& b : v) b = uint8_t(rng());
  return v;
}

// A chart mapping from the row-major 2×3 matrix the pack stores.
gpu::ChartMapping mapping(std::array<float, 6> m, bool cut_u, bool cut_v, glm::vec2 cut, bool wraps_u, bool wraps_v) {
  return {cut_u, cut_v, cut, glm::mat3x2(m[0], m[3], m[1], m[4], m[2], m[5]), wraps_u, wraps_v};
}

// A pyramid level and the images it numbers, appended to info.images.
void add_level(ContentInfo& info, uint32_t block, Layer layer, std::vector<uint8_t> shift, LevelCodec codec) {
  ObjectBlock& b = info.blocks[block];
  LayerPyramid& pyramid = b.layers[static_cast<size_t>(layer)];
  const uint32_t level = uint32_t(pyramid.levels.size());
  uint32_t cells = 1;
  for (size_t d = 0; d < shift.size(); ++d) cells *= (b.count[d] + (1u << shift[d]) - 1) >> shift[d];
  pyramid.levels.push_back({std::move(shift), uint32_t(info.images.size())});
  for (uint32_t c = 0; c < cells; ++c)
    info.images.push_back({codec, b.chart.width, b.chart.height, block, layer, level});
}

// Two objects over a 2×2 sample grid, one block each, pyramids of one to three levels.
ContentPack synthetic_pack() {
  ContentPack pack;
  ContentInfo& info = pack.info;
  info.frame_width = 320;
  info.frame_height = 240;
  info.samples = {2, 2};
  info.gamma = 2.2f;
  info.filter = gpu::FilterMode::Trilinear;
  info.objects = {"floor", "teapot.1"};

  ObjectBlock a;
  a.object = 0;
  a.first = {0, 0};
  a.count = {2, 2};
  a.chart = {64, 32, 60, 17,
             mapping({0.1f, -3.75e-7f, 1e-40f, 2.5f, 63.999996f, -0.0f}, true, false, {0.5f, 1e-30f}, false, true)};
  ObjectBlock b;
  b.object = 1;
  b.first = {0, 1};
  b.count = {2, 1};
  b.chart = {16, 16, 16, 16, mapping({16, 0, 0, 0, 16, 0}, false, true, {0.0f, 0.25f}, true, false)};
  info.blocks = {a, b};
  add_level(info, 0, Layer::Diffuse, {1, 1}, LevelCodec::Dct);
  add_level(info, 0, Layer::Diffuse, {0, 0}, LevelCodec::Dct);
  add_level(info, 0, Layer::Specular, {1, 1}, LevelCodec::Wavelet);
  add_level(info, 0, Layer::Specular, {0, 1}, LevelCodec::Wavelet);
  add_level(info, 0, Layer::Specular, {0, 0}, LevelCodec::Dct);
  add_level(info, 1, Layer::Diffuse, {1, 0}, LevelCodec::Wavelet);
  add_level(info, 1, Layer::Diffuse, {0, 0}, LevelCodec::Dct);
  add_level(info, 1, Layer::Specular, {1, 0}, LevelCodec::Dct);
  add_level(info, 1, Layer::Specular, {0, 0}, LevelCodec::Dct);

  std::mt19937 rng(7);
  for (size_t i = 0; i < info.images.size(); ++i)
    pack.images.push_back(random_bytes(rng, i == 3 ? 0 : 1 + rng() % 300));
  pack.space_json = R"({"version": 1, "dimensions": [{"name": "t", "samples": 2}, {"name": "u", "samples": 2}]})";
  pack.scene_glb = random_bytes(rng, 200);
  const uint8_t glb_header[12] = {'g', 'l', 'T', 'F', 2, 0, 0, 0, 200, 0, 0, 0};
  std::memcpy(pack.scene_glb.data(), glb_header, 12);
  return pack;
}

// The synthetic pack with environment maps for its second object: a distant map (faces 4 wide,
// one impostor, its hull split) and a local one (faces 2 wide, an impostor per sample).
ContentPack pack_with_maps() {
  ContentPack pack = synthetic_pack();
  ContentInfo& info = pack.info;
  const auto map_block = [&](Layer layer, uint32_t face, size_t impostors) {
    ObjectBlock b;
    b.object = 1;
    b.first = {0, 0};
    b.count = {2, 2};
    b.environment.face_size = face;
    b.environment.split_hull = layer == Layer::EnvironmentDistant;
    for (size_t i = 0; i < impostors; ++i)
      b.environment.impostors.push_back({uint8_t(i % 3), glm::vec3(0.5f * float(i), 1e-30f, -2.0f),
                                         glm::vec3(1.0f, 0.25f, 3.0e5f), glm::vec3(0.1f, -0.2f, float(i))});
    const uint32_t w = cube_atlas_width(face, layer == Layer::EnvironmentLocal), h = cube_atlas_height(face);
    b.chart = {w, h, w, h, {}};
    info.blocks.push_back(b);
  };
  map_block(Layer::EnvironmentDistant, 4, 1);
  add_level(info, 2, Layer::EnvironmentDistant, {1, 1}, LevelCodec::Dct);
  add_level(info, 2, Layer::EnvironmentDistant, {0, 0}, LevelCodec::Dct);
  map_block(Layer::EnvironmentLocal, 2, 4);
  add_level(info, 3, Layer::EnvironmentLocal, {1, 1}, LevelCodec::Wavelet);
  add_level(info, 3, Layer::EnvironmentLocal, {0, 1}, LevelCodec::Dct);
  add_level(info, 3, Layer::EnvironmentLocal, {0, 0}, LevelCodec::Dct);
  std::mt19937 rng(9);
  while (pack.images.size() < info.images.size()) pack.images.push_back(random_bytes(rng, 1 + rng() % 100));
  return pack;
}

// A small pack with every chunk and two-level pyramids: one object over 2×1 samples, six images
// of 3 to 8 bytes, so that every byte and every length of it can be tried.
ContentPack small_pack() {
  ContentPack pack;
  ContentInfo& info = pack.info;
  info.frame_width = 32;
  info.frame_height = 24;
  info.samples = {2, 1};
  info.gamma = 2.2f;
  info.filter = gpu::FilterMode::Bilinear;
  info.objects = {"floor"};
  ObjectBlock a;
  a.object = 0;
  a.first = {0, 0};
  a.count = {2, 1};
  a.chart = {8, 4, 7, 3, mapping({8, 0, 0, 0, 4, 0}, false, false, {0.0f, 0.0f}, false, false)};
  info.blocks = {a};
  add_level(info, 0, Layer::Diffuse, {1, 0}, LevelCodec::Dct);
  add_level(info, 0, Layer::Diffuse, {0, 0}, LevelCodec::Wavelet);
  add_level(info, 0, Layer::Specular, {1, 0}, LevelCodec::Wavelet);
  add_level(info, 0, Layer::Specular, {0, 0}, LevelCodec::Dct);
  std::mt19937 rng(11);
  for (size_t i = 0; i < info.images.size(); ++i) pack.images.push_back(random_bytes(rng, 3 + i));
  pack.space_json = R"({"version": 1, "dimensions": [{"name": "t", "samples": 2}, {"name": "u", "samples": 1}]})";
  pack.scene_glb = random_bytes(rng, 16);
  const uint8_t glb_header[12] = {'g', 'l', 'T', 'F', 2, 0, 0, 0, 16, 0, 0, 0};
  std::memcpy(pack.scene_glb.data(), glb_header, 12);
  return pack;
}

std::vector<uint8_t> read_bytes(const fs::path& path) {
  const std::vector<std::byte> b = read_file(path);
  return {reinterpret_cast<const uint8_t*>(b.data()), reinterpret_cast<const uint8_t*>(b.data()) + b.size()};
}
// A plain overwrite: the atomic writer's fsync would make thousands of corrupt files slow.
void write_bytes(const fs::path& path, std::span<const uint8_t> bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

uint32_t bits(float f) { return std::bit_cast<uint32_t>(f); }

void expect_same_info(const ContentInfo& x, const ContentInfo& y) {
  EXPECT_EQ(x.frame_width, y.frame_width);
  EXPECT_EQ(x.frame_height, y.frame_height);
  EXPECT_EQ(x.samples, y.samples);
  EXPECT_EQ(bits(x.gamma), bits(y.gamma));
  EXPECT_EQ(x.filter, y.filter);
  EXPECT_EQ(x.objects, y.objects);
  ASSERT_EQ(x.blocks.size(), y.blocks.size());
  for (size_t i = 0; i < x.blocks.size(); ++i) {
    const ObjectBlock &a = x.blocks[i], &b = y.blocks[i];
    EXPECT_EQ(a.object, b.object);
    EXPECT_EQ(a.first, b.first);
    EXPECT_EQ(a.count, b.count);
    EXPECT_EQ(a.chart.width, b.chart.width);
    EXPECT_EQ(a.chart.height, b.chart.height);
    EXPECT_EQ(a.chart.used_width, b.chart.used_width);
    EXPECT_EQ(a.chart.used_height, b.chart.used_height);
    const gpu::ChartMapping &ma = a.chart.mapping, &mb = b.chart.mapping;
    for (int k = 0; k < 6; ++k) EXPECT_EQ(bits(ma.uv_to_texture[k % 3][k / 3]), bits(mb.uv_to_texture[k % 3][k / 3]));
    EXPECT_EQ(ma.cut_u, mb.cut_u);
    EXPECT_EQ(ma.cut_v, mb.cut_v);
    for (int k = 0; k < 2; ++k) EXPECT_EQ(bits(ma.cut[k]), bits(mb.cut[k]));
    EXPECT_EQ(ma.wraps_u, mb.wraps_u);
    EXPECT_EQ(ma.wraps_v, mb.wraps_v);
    EXPECT_EQ(a.environment.face_size, b.environment.face_size);
    EXPECT_EQ(a.environment.split_hull, b.environment.split_hull);
    ASSERT_EQ(a.environment.impostors.size(), b.environment.impostors.size());
    for (size_t k = 0; k < a.environment.impostors.size(); ++k) {
      const MapImpostor &ia = a.environment.impostors[k], &ib = b.environment.impostors[k];
      EXPECT_EQ(ia.shape, ib.shape);
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(bits(ia.center[c]), bits(ib.center[c]));
        EXPECT_EQ(bits(ia.half_extent[c]), bits(ib.half_extent[c]));
        EXPECT_EQ(bits(ia.origin[c]), bits(ib.origin[c]));
      }
    }
    for (int l = 0; l < kLayerCount; ++l) {
      ASSERT_EQ(a.layers[l].levels.size(), b.layers[l].levels.size());
      for (size_t k = 0; k < a.layers[l].levels.size(); ++k) {
        EXPECT_EQ(a.layers[l].levels[k].shift, b.layers[l].levels[k].shift);
        EXPECT_EQ(a.layers[l].levels[k].first_image, b.layers[l].levels[k].first_image);
      }
    }
  }
  ASSERT_EQ(x.images.size(), y.images.size());
  for (size_t i = 0; i < x.images.size(); ++i) {
    EXPECT_EQ(x.images[i].codec, y.images[i].codec);
    EXPECT_EQ(x.images[i].width, y.images[i].width);
    EXPECT_EQ(x.images[i].height, y.images[i].height);
    EXPECT_EQ(x.images[i].block, y.images[i].block);
    EXPECT_EQ(x.images[i].layer, y.images[i].layer);
    EXPECT_EQ(x.images[i].level, y.images[i].level);
  }
}

// Recomputes every checksum of a pack from its own table, so a test can corrupt one thing only.
void fix_checksums(std::vector<uint8_t>& f) {
  uint64_t table = 0;
  uint32_t count = 0;
  std::memcpy(&table, f.data() + 24, 8);
  std::memcpy(&count, f.data() + 32, 4);
  for (uint32_t i = 0; i < count; ++i) {
    uint8_t* e = f.data() + table + i * kEntrySize;
    uint64_t offset = 0, size = 0;
    std::memcpy(&offset, e + 8, 8);
    std::memcpy(&size, e + 16, 8);
    const uint64_t sum = XXH64(f.data() + offset, size, 0);
    std::memcpy(e + 24, &sum, 8);
  }
  const uint64_t table_sum = XXH64(f.data() + table, count * kEntrySize, 0);
  std::memcpy(f.data() + kTableChecksumOffset, &table_sum, 8);
  const uint64_t header_sum = XXH64(f.data(), kHeaderChecksumOffset, 0);
  std::memcpy(f.data() + kHeaderChecksumOffset, &header_sum, 8);
}

TEST(Rfpack, RoundTripIsExact) {
  ScratchDir dir;
  const ContentPack pack = synthetic_pack();
  check_consistency(pack.info);
  write_rfpack(dir / "content.rfpack", pack);
  const Rfpack r = Rfpack::open(dir / "content.rfpack");
  expect_same_info(pack.info, r.info());
  EXPECT_EQ(r.space_json(), pack.space_json);
  EXPECT_TRUE(std::ranges::equal(r.scene_glb(), pack.scene_glb));
  ASSERT_EQ(r.image_count(), pack.images.size());
  for (size_t i = 0; i < pack.images.size(); ++i) {
    EXPECT_TRUE(std::ranges::equal(r.image(i), pack.images[i])) << "image " << i;
    EXPECT_EQ(r.image_bytes(i), pack.images[i].size());
  }
  EXPECT_EQ(r.file_size(), fs::file_size(dir / "content.rfpack"));
  EXPECT_EQ(r.chunks().size(), 4u);  // INFO, SPCE, SCNE, IMGS
  EXPECT_EQ(pack.info.images.size(), 18u);

  const PackSizes s = pack_sizes(r);
  uint64_t total = 0, diffuse = 0, obj1 = 0, top = 0;
  for (size_t i = 0; i < pack.images.size(); ++i) {
    const ImageEntry& e = pack.info.images[i];
    total += pack.images[i].size();
    if (e.layer == Layer::Diffuse) diffuse += pack.images[i].size();
    if (e.block == 1) obj1 += pack.images[i].size();
    if (e.level == 0) top += pack.images[i].size();
  }
  EXPECT_EQ(s.images, total);
  EXPECT_EQ(s.per_layer[0], diffuse);
  EXPECT_EQ(s.per_layer[0] + s.per_layer[1], total);
  EXPECT_EQ(s.per_object[1], obj1);
  EXPECT_EQ(s.per_object[0] + s.per_object[1], total);
  ASSERT_EQ(s.per_level.size(), 3u);
  EXPECT_EQ(s.per_level[0], top);
  EXPECT_EQ(s.per_codec[1] + s.per_codec[2], total);
  EXPECT_EQ(s.scene, pack.scene_glb.size());
  EXPECT_EQ(s.space, pack.space_json.size());
  EXPECT_EQ(s.file, s.info + s.space + s.scene + s.images + s.overhead);
  // Padding is under one 64-byte alignment per chunk, beyond the 64-byte header and the table.
  EXPECT_LT(s.overhead, 64 + 32 * r.chunks().size() + 64 * r.chunks().size());
  const std::string text = describe(r);
  EXPECT_NE(text.find("teapot.1"), std::string::npos) << text;
  EXPECT_NE(text.find("specular"), std::string::npos) << text;
}

TEST(Rfpack, EnvironmentMapsRoundTripAsVersion3AndTexturesAloneStayVersion2) {
  ScratchDir dir;
  const ContentPack pack = pack_with_maps();
  write_rfpack(dir / "maps.rfpack", pack);
  const Rfpack r = Rfpack::open(dir / "maps.rfpack");
  EXPECT_EQ(r.version(), 3u);
  expect_same_info(pack.info, r.info());
  for (size_t i = 0; i < pack.images.size(); ++i) EXPECT_TRUE(std::ranges::equal(r.image(i), pack.images[i])) << i;
  EXPECT_EQ(r.info().blocks[3].environment.impostor(2).shape, 2);
  EXPECT_EQ(r.info().blocks[2].environment.impostor(3).shape, 0) << "one impostor serves every sample";
  const PackSizes s = pack_sizes(r);
  uint64_t local = 0, distant = 0;
  for (size_t i = 0; i < pack.images.size(); ++i) {
    if (pack.info.images[i].layer == Layer::EnvironmentLocal) local += pack.images[i].size();
    if (pack.info.images[i].layer == Layer::EnvironmentDistant) distant += pack.images[i].size();
  }
  EXPECT_GT(local, 0u);
  EXPECT_EQ(s.per_layer[2], local);
  EXPECT_EQ(s.per_layer[3], distant);
  EXPECT_NE(describe(r).find("distant maps " + std::to_string(distant)), std::string::npos) << describe(r);
  // Without maps the writer keeps to version 2, which older readers take.
  write_rfpack(dir / "textures.rfpack", synthetic_pack());
  const std::vector<uint8_t> bytes = read_bytes(dir / "textures.rfpack");
  uint32_t version = 0;
  std::memcpy(&version, bytes.data() + kVersionOffset, 4);
  EXPECT_EQ(version, 2u);
  EXPECT_EQ(Rfpack::open(dir / "textures.rfpack").version(), 2u);
}

TEST(Rfpack, MovedPackKeepsItsMap) {
  ScratchDir dir;
  const ContentPack pack = synthetic_pack();
  write_rfpack(dir / "a.rfpack", pack);
  Rfpack a = Rfpack::open(dir / "a.rfpack");
  Rfpack b = std::move(a);
  EXPECT_TRUE(std::ranges::equal(b.image(5), pack.images[5]));
  a = Rfpack::open(dir / "a.rfpack");
  a = std::move(b);
  EXPECT_TRUE(std::ranges::equal(a.image(7), pack.images[7]));
}

TEST(Rfpack, OutputIsDeterministic) {
  ScratchDir dir;
  write_rfpack(dir / "a.rfpack", synthetic_pack());
  write_rfpack(dir / "b.rfpack", synthetic_pack());
  EXPECT_EQ(read_bytes(dir / "a.rfpack"), read_bytes(dir / "b.rfpack"));
}

TEST(Rfpack, RefusesEverySingleByteFlip) {
  // Every byte of the small pack, each changed three ways (its lowest bit, its highest, all bits).
  ScratchDir dir;
  write_rfpack(dir / "good.rfpack", small_pack());
  const std::vector<uint8_t> good = read_bytes(dir / "good.rfpack");
  const fs::path path = dir / "bad.rfpack";
  int checksum_messages = 0, flips = 0;
  for (size_t at = 0; at < good.size(); ++at)
    for (const uint8_t mask : {uint8_t{0x01}, uint8_t{0x80}, uint8_t{0xff}}) {
      std::vector<uint8_t> bad = good;
      bad[at] ^= mask;
      write_bytes(path, bad);
      const Error e = expect_error([&] { Rfpack::open(path); });
      EXPECT_EQ(e.kind(), ErrorKind::BadInput) << "byte " << at << " ^ " << int(mask) << ": " << e.what();
      EXPECT_EQ(e.file(), path.string());
      checksum_messages += std::string(e.what()).find("checksum") != std::string::npos;
      ++flips;
    }
  // Most bytes are chunk or table bytes, covered by a checksum, rather than header fields or padding.
  EXPECT_GT(checksum_messages, flips / 2);
  std::printf("%d of %d flips reported as a checksum failure; file %zu bytes\n", checksum_messages, flips, good.size());
}

TEST(Rfpack, RefusesRandomByteFlipsOfALargerPack) {
  ScratchDir dir;
  write_rfpack(dir / "good.rfpack", synthetic_pack());
  const std::vector<uint8_t> good = read_bytes(dir / "good.rfpack");
  std::mt19937 rng(20261213);
  int checksum_messages = 0;
  for (int trial = 0; trial < 400; ++trial) {
    std::vector<uint8_t> bad = good;
    const size_t at = rng() % bad.size();
    bad[at] ^= uint8_t(1 + rng() % 255);
    const fs::path path = dir / "bad.rfpack";
    write_bytes(path, bad);
    const Error e = expect_error([&] { Rfpack::open(path); });
    EXPECT_EQ(e.kind(), ErrorKind::BadInput) << "byte " << at << ": " << e.what();
    EXPECT_EQ(e.file(), path.string());
    checksum_messages += std::string(e.what()).find("checksum") != std::string::npos;
  }
  EXPECT_GT(checksum_messages, 200);
  std::printf("%d of 400 flips reported as a checksum failure; file %zu bytes\n", checksum_messages,
              good.size());  // most bytes are chunk or table bytes, not padding
}

TEST(Rfpack, RefusesEveryTruncationAndTrailingData) {
  // Every length of the small pack short of the whole file, then one byte too many.
  ScratchDir dir;
  write_rfpack(dir / "good.rfpack", small_pack());
  const std::vector<uint8_t> good = read_bytes(dir / "good.rfpack");
  const fs::path path = dir / "bad.rfpack";
  for (size_t n = 0; n < good.size(); ++n) {
    write_bytes(path, std::span(good).first(n));
    const Error e = expect_error([&] { Rfpack::open(path); });
    EXPECT_EQ(e.kind(), ErrorKind::BadInput) << n;
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << n << ": " << e.what();
  }
  std::vector<uint8_t> longer = good;
  longer.push_back(0);
  write_bytes(path, longer);
  EXPECT_EQ(expect_error([&] { Rfpack::open(path); }).kind(), ErrorKind::BadInput);
}

TEST(Rfpack, RefusesSpreadTruncationsOfALargerPackAndTrailingData) {
  ScratchDir dir;
  write_rfpack(dir / "good.rfpack", synthetic_pack());
  const std::vector<uint8_t> good = read_bytes(dir / "good.rfpack");
  const fs::path path = dir / "bad.rfpack";
  // Every length through the header and the table's start, 256 spread over the rest, and one
  // byte either side of each chunk's start and end (writing thousands of files is slow here).
  std::set<size_t> lengths;
  for (size_t n = 0; n < 192; ++n) lengths.insert(n);
  for (size_t k = 0; k < 256; ++k) lengths.insert(k * good.size() / 256);
  const Rfpack r = Rfpack::open(dir / "good.rfpack");
  for (const RfpackChunk& c : r.chunks())
    for (const uint64_t at : {c.offset, c.offset + c.size})
      for (const uint64_t n : {at - 1, at, at + 1})
        if (n < good.size()) lengths.insert(n);
  EXPECT_GT(lengths.size(), 430u);
  for (const size_t n : lengths) {
    write_bytes(path, std::span(good).first(n));
    const Error e = expect_error([&] { Rfpack::open(path); });
    EXPECT_EQ(e.kind(), ErrorKind::BadInput) << n;
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << n << ": " << e.what();
  }
  std::vector<uint8_t> longer = good;
  longer.push_back(0);
  write_bytes(path, longer);
  expect_error([&] { Rfpack::open(path); });
}

TEST(Rfpack, CorruptInfoWithValidChecksumsNeverCrashes) {
  // Checksums fixed up after each flip, so the content-info decoder itself sees the damage.
  ScratchDir dir;
  for (const ContentPack& pack : {synthetic_pack(), pack_with_maps()}) {
    write_rfpack(dir / "good.rfpack", pack);
    const std::vector<uint8_t> good = read_bytes(dir / "good.rfpack");
    uint64_t info_offset = 0, info_size = 0;
    std::memcpy(&info_offset, good.data() + 64 + 8, 8);
    std::memcpy(&info_size, good.data() + 64 + 16, 8);
    ASSERT_EQ(std::memcmp(good.data() + 64, "INFO", 4), 0);
    std::mt19937 rng(5);
    int refused = 0;
    for (int trial = 0; trial < 300; ++trial) {
      std::vector<uint8_t> bad = good;
      const size_t at = info_offset + rng() % info_size;
      bad[at] = trial % 3 == 0 ? 0xff : uint8_t(bad[at] ^ (1 + rng() % 255));
      fix_checksums(bad);
      write_bytes(dir / "bad.rfpack", bad);
      try {
        Rfpack::open(dir / "bad.rfpack");  // a flipped float may still be valid content
      } catch (const Error& e) {
        EXPECT_EQ(e.kind(), ErrorKind::BadInput) << e.what();
        ++refused;
      }
    }
    EXPECT_GT(refused, 100);
    std::printf("%d of 300 content-info flips refused\n", refused);
  }
}

TEST(Rfpack, RefusesAFutureVersionByNumber) {
  ScratchDir dir;
  write_rfpack(dir / "good.rfpack", synthetic_pack());
  std::vector<uint8_t> f = read_bytes(dir / "good.rfpack");
  const uint32_t next = kRfpackVersion + 1;
  std::memcpy(f.data() + kVersionOffset, &next, 4);
  fix_checksums(f);
  write_bytes(dir / "next.rfpack", f);
  const Error e = expect_error([&] { Rfpack::open(dir / "next.rfpack"); });
  EXPECT_EQ(e.kind(), ErrorKind::BadInput);
  EXPECT_NE(std::string(e.what()).find(fmt::format("version {} is newer", next)), std::string::npos) << e.what();
  // Version 1 (before blocks recorded their unseen leaves) is refused with what to do.
  const uint32_t one = 1;
  std::memcpy(f.data() + kVersionOffset, &one, 4);
  fix_checksums(f);
  write_bytes(dir / "v1.rfpack", f);
  const Error old = expect_error([&] { Rfpack::open(dir / "v1.rfpack"); });
  EXPECT_EQ(old.kind(), ErrorKind::BadInput);
  EXPECT_NE(
      std::string(old.what()).find("version 1 is older than this build reads (2): run `rayfold-compile encode` again"),
      std::string::npos)
      << old.what();
}

TEST(Rfpack, RefusesOtherFiles) {
  ScratchDir dir;
  write_text_file_atomic(dir / "text.rfpack", "{\"not\": \"a pack\"}\n");
  EXPECT_NE(std::string(expect_error([&] { Rfpack::open(dir / "text.rfpack"); }).what()).find("not an .rfpack"),
            std::string::npos);
  EXPECT_EQ(expect_error([&] { Rfpack::open(dir / "missing.rfpack"); }).kind(), ErrorKind::BadInput);
  EXPECT_EQ(expect_error([&] { Rfpack::open(dir.path()); }).kind(), ErrorKind::BadInput);
  // CR LF → LF, as a text-mode transfer does, breaks the magic.
  write_rfpack(dir / "good.rfpack", synthetic_pack());
  std::vector<uint8_t> f = read_bytes(dir / "good.rfpack");
  f.erase(f.begin() + 5);
  write_bytes(dir / "mangled.rfpack", f);
  EXPECT_NE(std::string(expect_error([&] { Rfpack::open(dir / "mangled.rfpack"); }).what()).find("magic"),
            std::string::npos);
}

TEST(Rfpack, FailedWriteLeavesNoFile) {
  ScratchDir dir;
  write_text_file_atomic(dir / "plain", "a file, not a directory");
  const Error e = expect_error([&] { write_rfpack(dir / "plain" / "content.rfpack", synthetic_pack()); });
  EXPECT_NE(e.kind(), ErrorKind::Usage);
  // A directory in the destination's place: the temporary is written, the rename fails.
  fs::create_directory(dir / "taken.rfpack");
  fs::create_directory(dir / "taken.rfpack" / "inside");
  expect_error([&] { write_rfpack(dir / "taken.rfpack", synthetic_pack()); });
  std::vector<std::string> left;
  for (const auto& entry : fs::directory_iterator(dir.path())) left.push_back(entry.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"plain", "taken.rfpack"}));
}

TEST(Rfpack, WriterRefusesAMismatchedPack) {
  ScratchDir dir;
  ContentPack pack = synthetic_pack();
  pack.images.pop_back();
  EXPECT_EQ(expect_error([&] { write_rfpack(dir / "a.rfpack", pack); }).kind(), ErrorKind::Internal);
  pack = synthetic_pack();
  pack.scene_glb[0] = 'x';
  EXPECT_EQ(expect_error([&] { write_rfpack(dir / "a.rfpack", pack); }).kind(), ErrorKind::Internal);
  EXPECT_FALSE(fs::exists(dir / "a.rfpack"));
}

// One thing of a consistent info broken, and a phrase the refusal must contain.
struct BrokenInfo {
  const char* what;
  void (*breaks)(ContentInfo&);
};

void expect_each_refused(const ContentInfo& good, std::span<const BrokenInfo> cases) {
  EXPECT_NO_THROW(check_consistency(good));
  for (const BrokenInfo& c : cases) {
    ContentInfo info = good;
    c.breaks(info);
    const Error e = expect_error([&] { check_consistency(info); });
    EXPECT_EQ(e.kind(), ErrorKind::BadInput) << c.what;
    EXPECT_NE(std::string(e.what()).find(c.what), std::string::npos) << c.what << ": " << e.what();
  }
}

TEST(CheckConsistency, RejectsBrokenEnvironmentMaps) {
  const ContentInfo good = pack_with_maps().info;
  const BrokenInfo cases[] = {
      {"atlas for cube faces", [](ContentInfo& i) { i.blocks[2].chart.width = 16; }},
      {"impostors for 4 samples", [](ContentInfo& i) { i.blocks[3].environment.impostors.pop_back(); }},
      {"exactly one environment pyramid",
       [](ContentInfo& i) { i.blocks[2].layers[size_t(Layer::EnvironmentLocal)] = i.blocks[3].layers[2]; }},
      {"non-finite", [](ContentInfo& i) { i.blocks[2].environment.impostors[0].origin.y = std::nanf(""); }},
      {"no volume", [](ContentInfo& i) { i.blocks[2].environment.impostors[0].half_extent.x = 0.0f; }},
      {"unknown shape", [](ContentInfo& i) { i.blocks[3].environment.impostors[1].shape = 3; }},
      {"not a power of two up to 4096", [](ContentInfo& i) { i.blocks[2].environment.face_size = 3; }},
      {"environment-map fields", [](ContentInfo& i) { i.blocks[0].environment.split_hull = true; }},
      // A second distant map of the object over one of the first one's samples.
      {"overlap",
       [](ContentInfo& i) {
         ObjectBlock b = i.blocks[2];
         b.first = {1, 1};
         b.count = {1, 1};
         b.layers = {};
         b.layers[size_t(Layer::EnvironmentDistant)].levels = {{{0, 0}, uint32_t(i.images.size())}};
         i.images.push_back({LevelCodec::Dct, b.chart.width, b.chart.height, 4, Layer::EnvironmentDistant, 0});
         i.blocks.push_back(b);
       }},
  };
  expect_each_refused(good, cases);
}

TEST(CheckConsistency, RejectsBrokenInfos) {
  const ContentInfo good = synthetic_pack().info;
  const BrokenInfo cases[] = {
      {"there are", [](ContentInfo& i) { i.blocks[1].layers[0].levels[1].first_image = 40; }},
      {"shifts", [](ContentInfo& i) { i.blocks[0].layers[1].levels[1].shift = {0}; }},
      {"entry says", [](ContentInfo& i) { i.images[2].layer = Layer::Specular; }},
      {"entry says", [](ContentInfo& i) { i.images[0].block = 1; }},
      {"entry says", [](ContentInfo& i) { i.images[4].level = 0; }},
      {"last level", [](ContentInfo& i) { i.blocks[0].layers[0].levels.pop_back(); }},
      {"count 0", [](ContentInfo& i) { i.blocks[1].count[0] = 0; }},
      {"exceed", [](ContentInfo& i) { i.blocks[1].first[1] = 2; }},
      {"objects", [](ContentInfo& i) { i.blocks[1].object = 2; }},
      {"top level", [](ContentInfo& i) { i.blocks[0].layers[1].levels.erase(i.blocks[0].layers[1].levels.begin()); }},
      {"no pyramid", [](ContentInfo& i) { i.images.push_back(i.images.back()); }},
      {"needs a diffuse pyramid", [](ContentInfo& i) { i.blocks[1].layers[0].levels.clear(); }},
      {"0 samples", [](ContentInfo& i) { i.samples[1] = 0; }},
      {"frame size", [](ContentInfo& i) { i.frame_width = 0; }},
      {"power of two", [](ContentInfo& i) { i.blocks[0].chart.width = 48; }},
      {"overlap", [](ContentInfo& i) { i.blocks[1].object = 0; }},
      {"twice", [](ContentInfo& i) { i.objects[1] = "floor"; }},
  };
  expect_each_refused(good, cases);
}

}  // namespace
}  // namespace rayfold::codec
