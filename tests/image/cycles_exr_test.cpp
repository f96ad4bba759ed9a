// The real Cycles renders in shared/samples/cycles-cornell: the layout `rayfold-compile import`
// depends on, pinned down so that a Blender upgrade that changes it fails here first.

#include <bit>
#include <cmath>
#include <cstdint>
#include <map>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/image/color.h"
#include "engine/image/exr.h"
#include "engine/image/png.h"
#include "tests/support/shared_sample.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace fs = std::filesystem;
namespace {

class CyclesSample : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::shared_dir() / "samples/cycles-cornell";
    RAYFOLD_NEED_SHARED_SAMPLE(dir_ / "sample_0000.exr");
    file_ = read_exr(dir_ / "sample_0000.exr");
  }

  const ExrPart& part() const { return file_.parts.at(0); }

  fs::path dir_;
  ExrFile file_;
};

const std::vector<std::string> kObjects = {"floor",   "backwall", "leftwall", "rightwall",
                                           "ceiling", "ball",     "cube",     "lamp"};

}  // namespace

TEST_F(CyclesSample, IsOneUnnamedPartOfNamedLayers) {
  ASSERT_EQ(file_.parts.size(), 1u);
  EXPECT_EQ(part().name, "");
  EXPECT_EQ(part().width, 160);
  EXPECT_EQ(part().height, 120);
  for (const char* pass : {"DiffDir", "DiffInd", "DiffCol", "GlossDir", "GlossInd", "GlossCol", "TransDir", "TransInd",
                           "TransCol", "Emit"})
    for (const char* c : {".R", ".G", ".B"})
      EXPECT_NE(part().find_channel(std::string("ViewLayer.") + pass + c), nullptr) << pass << c;
  for (const char* c : {".R", ".G", ".B", ".A"})
    EXPECT_NE(part().find_channel(std::string("ViewLayer.Combined") + c), nullptr) << c;
  EXPECT_NE(part().find_channel("ViewLayer.IndexOB.X"), nullptr);
  // Cryptomatte channels are lowercase r, g, b, a.
  for (const char* rank : {"00", "01", "02"})
    for (const char* c : {".r", ".g", ".b", ".a"})
      EXPECT_NE(part().find_channel(std::string("ViewLayer.CryptoObject") + rank + c), nullptr) << rank << c;
  EXPECT_EQ(part().channels.size(), 4u + 10u * 3u + 1u + 3u * 4u);
}

TEST_F(CyclesSample, CombinedIsFiniteAndPlausible) {
  const Image combined = part().layer_rgba("ViewLayer.Combined");  // read_exr has checked finiteness
  double sum = 0.0;
  float lowest = 1e30f, highest = -1e30f;
  for (const glm::vec4& p : combined.pixels()) {
    sum += (p.r + p.g + p.b) / 3.0;
    lowest = std::min({lowest, p.r, p.g, p.b});
    highest = std::max({highest, p.r, p.g, p.b});
    EXPECT_EQ(p.a, 1.0f) << "the camera sees only the closed room";
  }
  const double mean = sum / static_cast<double>(combined.pixel_count());
  std::printf("Combined: mean %.5f, min %.5f, max %.5f\n", mean, lowest, highest);
  // A dim room lit by a lamp and a small light: about 0.05 in the first sample.
  EXPECT_GT(mean, 0.01);
  EXPECT_LT(mean, 1.0);
  EXPECT_GE(lowest, 0.0f);
}

TEST_F(CyclesSample, LightPassesSumToCombined) {
  // Blender's compositing identity: Combined = Σ (Dir + Ind)·Col over diffuse, glossy and
  // transmission, plus Emit (no world or volume in this scene).
  auto layer = [&](const std::string& pass) { return part().layer_rgba("ViewLayer." + pass); };
  const Image combined = layer("Combined");
  Image sum(combined.width(), combined.height(), glm::vec4(0.0f));
  for (const std::string kind : {"Diff", "Gloss", "Trans"}) {
    const Image direct = layer(kind + "Dir"), indirect = layer(kind + "Ind"), colour = layer(kind + "Col");
    for (size_t i = 0; i < sum.pixel_count(); ++i)
      sum.pixels()[i] += (direct.pixels()[i] + indirect.pixels()[i]) * colour.pixels()[i];
  }
  const Image emit = layer("Emit");
  double worst = 0.0, total = 0.0;
  for (size_t i = 0; i < sum.pixel_count(); ++i) {
    for (int c = 0; c < 3; ++c) {
      const double d =
          std::abs(static_cast<double>(sum.pixels()[i][c]) + emit.pixels()[i][c] - combined.pixels()[i][c]);
      worst = std::max(worst, d / std::max(1.0, static_cast<double>(combined.pixels()[i][c])));
      total += d;
    }
  }
  std::printf("light passes vs Combined: worst relative %.3g, mean abs %.3g\n", worst,
              total / (3.0 * static_cast<double>(sum.pixel_count())));
  EXPECT_LT(worst, 1e-3);
}

TEST_F(CyclesSample, CryptomatteManifestNamesTheObjects) {
  // Find the Cryptomatte key by its layer name rather than hard-coding the hash-derived key.
  std::string key;
  for (const auto& [name, value] : part().string_attributes)
    if (name.starts_with("cryptomatte/") && name.ends_with("/name") && value == "ViewLayer.CryptoObject")
      key = name.substr(12, name.size() - 12 - 5);
  ASSERT_FALSE(key.empty()) << "no cryptomatte/<key>/name = ViewLayer.CryptoObject attribute";
  EXPECT_EQ(key, "542cafa");
  const std::string prefix = "cryptomatte/" + key + "/";
  EXPECT_EQ(part().string_attributes.at(prefix + "hash"), "MurmurHash3_32");
  EXPECT_EQ(part().string_attributes.at(prefix + "conversion"), "uint32_to_float32");
  ASSERT_TRUE(part().string_attributes.contains(prefix + "manifest"));

  const nlohmann::json manifest = nlohmann::json::parse(part().string_attributes.at(prefix + "manifest"));
  ASSERT_TRUE(manifest.is_object());
  std::map<uint32_t, std::string> name_of_id;
  for (const auto& [name, id] : manifest.items()) {
    ASSERT_TRUE(id.is_string()) << name;
    const std::string hex = id.get<std::string>();
    ASSERT_EQ(hex.size(), 8u) << name << ": " << hex;
    ASSERT_EQ(hex.find_first_not_of("0123456789abcdef"), std::string::npos) << name << ": " << hex;
    name_of_id[static_cast<uint32_t>(std::stoul(hex, nullptr, 16))] = name;
  }
  std::set<std::string> names;
  for (const auto& [id, name] : name_of_id) names.insert(name);
  EXPECT_EQ(names, std::set<std::string>(kObjects.begin(), kObjects.end())) << "the glTF node names";

  // Each rank holds (id, coverage) pairs in (r, g) and (b, a); ids are the manifest's hashes
  // stored as float bits, and coverage over all six ranks sums to 1 in a covered pixel.
  std::vector<Image> ranks;
  for (const char* r : {"00", "01", "02"})
    ranks.push_back(part().layer_rgba(std::string("ViewLayer.CryptoObject") + r));
  std::set<std::string> seen;
  double worst_sum_error = 0.0;
  for (size_t i = 0; i < ranks[0].pixel_count(); ++i) {
    double coverage = 0.0;
    for (const Image& rank : ranks) {
      const glm::vec4 p = rank.pixels()[i];
      for (const auto& [id, weight] : {std::pair{p.r, p.g}, std::pair{p.b, p.a}}) {
        if (weight == 0.0f) continue;
        const auto found = name_of_id.find(std::bit_cast<uint32_t>(id));
        ASSERT_NE(found, name_of_id.end()) << "pixel " << i << ": id bits not in the manifest";
        seen.insert(found->second);
        coverage += weight;
      }
    }
    worst_sum_error = std::max(worst_sum_error, std::abs(coverage - 1.0));
  }
  std::string seen_list;
  for (const std::string& name : seen) seen_list += " " + name;
  std::printf("Cryptomatte: %zu objects seen (%s), worst |coverage sum - 1| %.3g\n", seen.size(), seen_list.c_str(),
              worst_sum_error);
  EXPECT_LT(worst_sum_error, 1e-3);
  EXPECT_GE(seen.size(), 6u);
}

TEST_F(CyclesSample, PngPreviewIsCombinedInSrgb) {
  RAYFOLD_NEED_SHARED_SAMPLE(dir_ / "sample_0000.png");
  const Image preview = read_png(dir_ / "sample_0000.png", /*decode_srgb=*/false);
  const Image combined = linear_to_srgb(part().layer_rgba("ViewLayer.Combined"));
  ASSERT_EQ(preview.width(), combined.width());
  ASSERT_EQ(preview.height(), combined.height());
  double total = 0.0, worst = 0.0;
  for (size_t i = 0; i < preview.pixel_count(); ++i) {
    for (int c = 0; c < 3; ++c) {
      const double d = std::abs(preview.pixels()[i][c] - std::clamp(combined.pixels()[i][c], 0.0f, 1.0f));
      total += d;
      worst = std::max(worst, d);
    }
  }
  const double mean = total / (3.0 * static_cast<double>(preview.pixel_count()));
  std::printf("preview PNG vs sRGB(Combined): mean %.3g, worst %.3g (in 1/255: %.2f, %.2f)\n", mean, worst, mean * 255,
              worst * 255);
  // Blender dithers its 8-bit output, so pixels differ by more than rounding alone would allow.
  EXPECT_LT(mean, 1.0 / 255.0);
  EXPECT_LT(worst, 3.0 / 255.0);
}

TEST_F(CyclesSample, EverySampleHasTheSameLayout) {
  std::vector<std::string> expected;
  for (const ExrChannel& c : part().channels) expected.push_back(c.name);
  int count = 0;
  for (const auto& entry : fs::directory_iterator(dir_)) {
    if (entry.path().extension() != ".exr") continue;
    SCOPED_TRACE(entry.path().string());
    const ExrFile file = read_exr(entry.path());  // finite, or this throws
    ASSERT_EQ(file.parts.size(), 1u);
    std::vector<std::string> names;
    for (const ExrChannel& c : file.parts[0].channels) names.push_back(c.name);
    EXPECT_EQ(names, expected);
    EXPECT_EQ(file.parts[0].width, 160);
    EXPECT_TRUE(file.parts[0].string_attributes.contains("cryptomatte/542cafa/manifest"));
    ++count;
  }
  EXPECT_EQ(count, 8);
}

}  // namespace rayfold
