// Cryptomatte decoding: MurmurHash3 against published vectors and against the manifest Blender
// wrote for the Cycles samples, the float-exponent rule, and per-object coverage.

#include <algorithm>
#include <bit>
#include <cmath>
#include <set>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/error.h"
#include "engine/image/cryptomatte.h"
#include "engine/image/exr.h"
#include "tests/support/shared_sample.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {
namespace fs = std::filesystem;

const std::vector<std::string> kCornellObjects = {"floor",   "backwall", "leftwall", "rightwall",
                                                  "ceiling", "ball",     "cube",     "lamp"};

using test::cornell_dir;

// A two-object Cryptomatte of 2×1 pixels, one rank: pixel 0 is 3/4 "a" and 1/4 "b".
ExrPart tiny_cryptomatte(const std::string& manifest) {
  ExrPart part;
  part.width = 2;
  part.height = 1;
  const float a = std::bit_cast<float>(cryptomatte_id("a")), b = std::bit_cast<float>(cryptomatte_id("b"));
  part.channels = {{"CryptoObject00.r", {a, b}},
                   {"CryptoObject00.g", {0.75f, 1.0f}},
                   {"CryptoObject00.b", {b, 0.0f}},
                   {"CryptoObject00.a", {0.25f, 0.0f}}};
  part.string_attributes = {{"cryptomatte/0123abc/name", "CryptoObject"},
                            {"cryptomatte/0123abc/hash", "MurmurHash3_32"},
                            {"cryptomatte/0123abc/conversion", "uint32_to_float32"},
                            {"cryptomatte/0123abc/manifest", manifest}};
  return part;
}

std::string manifest_of(const std::vector<std::string>& names) {
  nlohmann::json m = nlohmann::json::object();
  for (const std::string& n : names) m[n] = fmt::format("{:08x}", murmur3_32(n));
  return m.dump();
}

}  // namespace

TEST(Murmur3, MatchesReferenceVectors) {
  // From the reference implementation's SMHasher verification set.
  EXPECT_EQ(murmur3_32("", 0), 0x00000000u);
  EXPECT_EQ(murmur3_32("", 1), 0x514e28b7u);
  EXPECT_EQ(murmur3_32("", 0xffffffffu), 0x81f16f39u);
  EXPECT_EQ(murmur3_32(std::string_view("\0\0\0\0", 4), 0), 0x2362f9deu);
  EXPECT_EQ(murmur3_32("aaaa", 0x9747b28cu), 0x5a97808au);
  EXPECT_EQ(murmur3_32("Hello, world!", 0x9747b28cu), 0x24884cbau);
  EXPECT_EQ(murmur3_32("The quick brown fox jumps over the lazy dog", 0x9747b28cu), 0x2fa826cdu);
  EXPECT_EQ(murmur3_32("hello"), 0x248bfa47u);
}

TEST(Cryptomatte, ExponentRuleKeepsIdsOrdinaryFloats) {
  EXPECT_EQ(cryptomatte_float_bits(0x3f800000u), 0x3f800000u);  // an ordinary exponent is kept
  EXPECT_EQ(cryptomatte_float_bits(0x00000001u), 0x00800001u);  // denormal → normal
  EXPECT_EQ(cryptomatte_float_bits(0x80000000u), 0x80800000u);  // -0 → normal
  EXPECT_EQ(cryptomatte_float_bits(0x7f800000u), 0x7f000000u);  // infinity → finite
  EXPECT_EQ(cryptomatte_float_bits(0xffc00001u), 0xff400001u);  // NaN → finite
  for (uint32_t h : {0x00000000u, 0x007fffffu, 0x7fffffffu, 0xff800000u}) {
    const float f = std::bit_cast<float>(cryptomatte_float_bits(h));
    EXPECT_TRUE(std::isnormal(f)) << std::hex << h;
  }
}

TEST(Cryptomatte, DecodesCoveragePerObject) {
  const ExrPart part = tiny_cryptomatte(manifest_of({"a", "b", "c"}));
  const Cryptomatte c = find_cryptomatte(part);
  EXPECT_EQ(c.key, "0123abc");
  EXPECT_EQ(c.ranks, std::vector<std::string>{"CryptoObject00"});
  EXPECT_TRUE(c.mismatched_names.empty());
  const std::vector<std::string> names = {"b", "a", "c"};
  const std::vector<Image> coverage = decode_cryptomatte_coverage(part, c, names);
  ASSERT_EQ(coverage.size(), 3u);
  EXPECT_EQ(coverage[0].at(0, 0), glm::vec4(0.25f));
  EXPECT_EQ(coverage[0].at(1, 0), glm::vec4(1.0f));
  EXPECT_EQ(coverage[1].at(0, 0), glm::vec4(0.75f));
  EXPECT_EQ(coverage[1].at(1, 0), glm::vec4(0.0f));
  EXPECT_EQ(coverage[2].at(0, 0), glm::vec4(0.0f));
}

TEST(Cryptomatte, RefusesWhatItCannotDecode) {
  const auto expect_bad = [](const std::function<void()>& f, const std::string& needle) {
    try {
      f();
      ADD_FAILURE() << "no error; expected '" << needle << "'";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::BadInput);
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  ExrPart part = tiny_cryptomatte(manifest_of({"a", "b"}));
  const std::vector<std::string> names = {"a", "teapot"};
  expect_bad([&] { decode_cryptomatte_coverage(part, find_cryptomatte(part), names); },
             "Cryptomatte manifest has no object 'teapot'");

  part.string_attributes["cryptomatte/0123abc/hash"] = "md5";
  expect_bad([&] { find_cryptomatte(part); }, "only MurmurHash3_32 is supported");

  part = tiny_cryptomatte(R"({"a": 12})");
  expect_bad([&] { find_cryptomatte(part); }, "must be a hex string");
  part = tiny_cryptomatte("{not json");
  expect_bad([&] { find_cryptomatte(part); }, "not valid JSON");

  part = tiny_cryptomatte(manifest_of({"a"}));
  part.string_attributes.erase("cryptomatte/0123abc/manifest");
  part.string_attributes["cryptomatte/0123abc/manif_file"] = "manifest.json";
  expect_bad([&] { find_cryptomatte(part); }, "sidecar");

  part = tiny_cryptomatte(manifest_of({"a"}));
  std::erase_if(part.channels, [](const ExrChannel& c) { return c.name == "CryptoObject00.a"; });
  expect_bad([&] { find_cryptomatte(part); }, "lacks some of its channels");

  part.string_attributes.clear();
  EXPECT_FALSE(has_cryptomatte(part));
  expect_bad([&] { find_cryptomatte(part); }, "no Cryptomatte");
}

TEST(Cryptomatte, FlagsManifestIdsThatAreNotTheNamesHash) {
  nlohmann::json manifest = nlohmann::json::parse(manifest_of({"a", "b"}));
  manifest["b"] = "12345678";
  const Cryptomatte c = find_cryptomatte(tiny_cryptomatte(manifest.dump()));
  EXPECT_EQ(c.mismatched_names, std::vector<std::string>{"b"});
  EXPECT_EQ(c.manifest.at("b"), 0x12345678u) << "the manifest is trusted";
}

TEST(CyclesCryptomatte, ManifestIdsAreMurmur3OfTheNodeNames) {
  RAYFOLD_NEED_SHARED_SAMPLE(cornell_dir() / "sample_0000.exr");
  const ExrFile file = read_exr(cornell_dir() / "sample_0000.exr");
  const ExrPart& part = file.parts.at(0);
  const Cryptomatte c = find_cryptomatte(part);
  EXPECT_EQ(c.key, "542cafa");
  EXPECT_EQ(c.layer, "ViewLayer.CryptoObject");
  EXPECT_EQ(c.ranks, (std::vector<std::string>{"ViewLayer.CryptoObject00", "ViewLayer.CryptoObject01",
                                               "ViewLayer.CryptoObject02"}));
  EXPECT_TRUE(c.mismatched_names.empty());

  // The raw manifest text, so this also holds the hex spelling Blender uses.
  const nlohmann::json manifest = nlohmann::json::parse(part.string_attributes.at("cryptomatte/542cafa/manifest"));
  EXPECT_EQ(manifest.size(), kCornellObjects.size());
  for (const std::string& name : kCornellObjects) {
    ASSERT_TRUE(manifest.contains(name)) << name;
    EXPECT_EQ(manifest[name].get<std::string>(), fmt::format("{:08x}", murmur3_32(name))) << name;
    EXPECT_EQ(c.manifest.at(name), cryptomatte_id(name)) << name;
    std::printf("%-10s murmur3 %08x, manifest %s\n", name.c_str(), murmur3_32(name),
                manifest[name].get<std::string>().c_str());
  }
  EXPECT_EQ(manifest["floor"], "7819c83c");
}

TEST(CyclesCryptomatte, CoverageOfTheSceneObjectsSumsToOne) {
  RAYFOLD_NEED_SHARED_SAMPLE(cornell_dir() / "sample_0000.exr");
  const ExrFile file = read_exr(cornell_dir() / "sample_0000.exr");
  const ExrPart& part = file.parts.at(0);
  const std::vector<Image> coverage = decode_cryptomatte_coverage(part, find_cryptomatte(part), kCornellObjects);
  double worst = 0.0;
  std::set<std::string> seen;
  for (size_t i = 0; i < coverage[0].pixel_count(); ++i) {
    double sum = 0.0;
    for (size_t o = 0; o < coverage.size(); ++o) {
      sum += coverage[o].pixels()[i].r;
      if (coverage[o].pixels()[i].r > 0.0f) seen.insert(kCornellObjects[o]);
    }
    worst = std::max(worst, std::abs(sum - 1.0));
  }
  std::printf("sample 0: worst |sum of coverage - 1| = %.3g over %zu pixels\n", worst, coverage[0].pixel_count());
  EXPECT_LE(worst, 1e-3) << "the room is closed: every pixel is covered";
  EXPECT_EQ(seen, (std::set<std::string>{"backwall", "ball", "cube", "floor", "leftwall", "rightwall"}));
}

}  // namespace rayfold
