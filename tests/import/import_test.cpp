// `rayfold-compile import` on the real Cycles renders in shared/samples/cycles-cornell: the gold
// layers it writes keep the layer identities, line up with a raster of the glTF camera, and bad
// input fails with one line and leaves the work directory untouched.

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/gpu/scene_raster.h"
#include "engine/image/cryptomatte.h"
#include "engine/image/exr.h"
#include "engine/scene/parameter_space.h"
#include "engine/trace/gold_layers.h"
#include "tests/support/shared_sample.h"
#include "tests/support/test_paths.h"
#include "tests/support/vulkan_fixture.h"

namespace rayfold {
namespace {
namespace fs = std::filesystem;

constexpr int kSamples = 8;
constexpr int kWidth = 160, kHeight = 120;

using test::cornell_dir;
using test::write_cornell_space;

fs::path sample_file(const fs::path& dir, int i) { return dir / fmt::format("sample_{:04}.exr", i); }

struct CommandResult {
  int code = -1;
  std::string output;
};

CommandResult run_import(const fs::path& space, const fs::path& work, const fs::path& from,
                         const std::string& extra = "") {
  CommandResult r;
  r.code =
      test::run_command(fmt::format("{} import {} --work {} --from {} {}", test::program("rayfold-compile").string(),
                                    space.string(), work.string(), from.string(), extra),
                        &r.output);
  return r;
}

void expect_one_line_error(const CommandResult& r, int code, const std::vector<std::string>& needles) {
  EXPECT_EQ(r.code, code) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_EQ(r.output.rfind("rayfold-compile: error: ", 0), 0u) << r.output;
  for (const std::string& needle : needles)
    EXPECT_NE(r.output.find(needle), std::string::npos) << "expected '" << needle << "' in: " << r.output;
}

// A folder of links to the shared samples, where a test can replace one file with a broken one.
void link_samples(const fs::path& folder) {
  fs::create_directories(folder);
  for (int i = 0; i < kSamples; ++i) fs::create_symlink(sample_file(cornell_dir(), i), sample_file(folder, i));
}

class CyclesImport : public ::testing::Test {
 protected:
  void SetUp() override {
    RAYFOLD_NEED_SHARED_SAMPLE(sample_file(cornell_dir(), 0));
    RAYFOLD_NEED_SHARED_SAMPLE(cornell_dir() / "cornell.gltf");
    space_ = write_cornell_space(dir_.path());
  }

  test::ScratchDir dir_;
  fs::path space_;
};

}  // namespace

TEST_F(CyclesImport, WritesGoldLayersThatKeepTheirIdentities) {
  const fs::path work = dir_ / "work";
  const CommandResult r = run_import(space_, work, cornell_dir());
  ASSERT_EQ(r.code, 0) << r.output;

  const std::vector<std::string> objects = {"floor",   "backwall", "leftwall", "rightwall",
                                            "ceiling", "ball",     "cube",     "lamp"};
  double worst_coverage = 0.0, worst_identity = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    SCOPED_TRACE(fmt::format("sample {}", i));
    const fs::path gold = work / "samples" / std::to_string(i) / "gold.exr";
    ASSERT_TRUE(fs::exists(gold));
    EXPECT_TRUE(fs::exists(gold.parent_path() / "gold.key"));
    const GoldLayers layers = read_gold_layers(gold);
    ASSERT_EQ(layers.width, kWidth);
    ASSERT_EQ(layers.height, kHeight);
    std::vector<std::string> names;
    for (const ObjectLayers& o : layers.objects) names.push_back(o.name);
    EXPECT_EQ(names, objects) << "the scene's objects, in scene order";
    EXPECT_EQ(layers.attributes.at("source_layout"), "cycles");
    EXPECT_EQ(layers.attributes.at("sample"), std::to_string(i));

    const ExrFile source = read_exr(sample_file(cornell_dir(), i));
    const Image source_combined = source.parts.at(0).layer_rgba("ViewLayer.Combined", "RGBA");
    size_t covered = 0;
    for (size_t p = 0; p < layers.combined.pixel_count(); ++p) {
      ASSERT_EQ(layers.combined.pixels()[p], source_combined.pixels()[p]) << "combined is Cycles' Combined";
      double coverage = 0.0;
      glm::dvec3 sum(layers.background.pixels()[p]);
      for (const ObjectLayers& o : layers.objects) {
        coverage += o.coverage.pixels()[p].r;
        sum += glm::dvec3(o.diffuse.pixels()[p]) + glm::dvec3(o.specular.pixels()[p]);
      }
      if (coverage > 0.0) {
        ++covered;
        worst_coverage = std::max(worst_coverage, std::abs(coverage - 1.0));
      }
      for (int c = 0; c < 3; ++c) {
        const double expected = layers.combined.pixels()[p][c];
        worst_identity = std::max(worst_identity, std::abs(sum[c] - expected) / std::max(1.0, std::abs(expected)));
      }
    }
    EXPECT_EQ(covered, layers.combined.pixel_count()) << "the camera sees only the closed room";

    // The chrome cube is the scene's one reflector: its Fresnel factor is Cycles' glossy colour
    // and its incident light the glossy light over it, all distant (no local split).
    ASSERT_EQ(layers.reflections.size(), 1u);
    const ReflectionLayers& cube = layers.reflections[0];
    EXPECT_EQ(cube.object, "cube");
    EXPECT_TRUE(cube.local.empty());
    const ObjectLayers& cube_layers = *layers.find("cube");
    const ExrPart& part = source.parts.at(0);
    const Image color = part.layer_rgba("ViewLayer.GlossCol", "RGB");
    const Image direct = part.layer_rgba("ViewLayer.GlossDir", "RGB");
    const Image indirect = part.layer_rgba("ViewLayer.GlossInd", "RGB");
    double glossy = 0.0;
    for (size_t p = 0; p < color.pixel_count(); ++p) {
      const float c = cube_layers.coverage.pixels()[p].r;
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(cube.fresnel.pixels()[p][k], c * color.pixels()[p][k]);
        const double gathered = double(c) * (double(direct.pixels()[p][k]) + double(indirect.pixels()[p][k]));
        ASSERT_NEAR(double(cube.distant.pixels()[p][k]) * double(color.pixels()[p][k]), gathered,
                    1e-5 * std::abs(gathered) + 1e-7)
            << "incident × colour gives back the glossy light";
        glossy += gathered;
      }
    }
    EXPECT_GT(glossy, 0.0) << "the cube reflects something";
  }
  std::printf(
      "8 Cycles samples: worst |sum of coverage - 1| on covered pixels %.3g; worst |diffuse + specular + "
      "background - combined| (relative above 1) %.3g\n",
      worst_coverage, worst_identity);
  EXPECT_LE(worst_coverage, 1e-3);
  EXPECT_LE(worst_identity, 1e-5) << "float rounding of a sum of eight products";

  const nlohmann::json report = nlohmann::json::parse(std::ifstream(work / "report.json"));
  EXPECT_EQ(report["import"]["samples"], kSamples);
  EXPECT_EQ(report["import"]["imported"], kSamples);
  EXPECT_EQ(report["import"]["layout"], "cycles");
  EXPECT_EQ(report["import"]["reflectors"], nlohmann::json::array({"cube"}));
  EXPECT_EQ(report["import"]["reflection_split"], "distant");
  EXPECT_NE(report["import"]["notes"][0].get<std::string>().find("the local split is unavailable"), std::string::npos);

  // Unchanged sources are not imported again.
  const auto written = fs::last_write_time(work / "samples/3/gold.exr");
  const CommandResult again = run_import(space_, work, cornell_dir(), "--samples 2-4");
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_EQ(fs::last_write_time(work / "samples/3/gold.exr"), written);
  const nlohmann::json second = nlohmann::json::parse(std::ifstream(work / "report.json"));
  EXPECT_EQ(second["import"]["samples"], 3);
  EXPECT_EQ(second["import"]["skipped"], 3);
}

TEST_F(CyclesImport, MissingChannelsWriteNothing) {
  const fs::path from = dir_ / "from";
  link_samples(from);
  // A later sample is broken, so the valid samples before it must not be written either.
  ExrFile broken = read_exr(sample_file(cornell_dir(), 5));
  std::erase_if(broken.parts[0].channels, [](const ExrChannel& c) { return c.name == "ViewLayer.DiffInd.G"; });
  fs::remove(sample_file(from, 5));
  write_exr(sample_file(from, 5), broken);

  const fs::path work = dir_ / "work";
  expect_one_line_error(run_import(space_, work, from), 65,
                        {"EXR has no channel 'ViewLayer.DiffInd.G'", sample_file(from, 5).string(), "sample 5"});
  EXPECT_FALSE(fs::exists(work));
}

TEST_F(CyclesImport, MissingGlossyPassesOfAReflectorWriteNothing) {
  const fs::path from = dir_ / "from";
  link_samples(from);
  ExrFile broken = read_exr(sample_file(cornell_dir(), 2));
  std::erase_if(broken.parts[0].channels, [](const ExrChannel& c) { return c.name == "ViewLayer.GlossCol.B"; });
  fs::remove(sample_file(from, 2));
  write_exr(sample_file(from, 2), broken);

  const fs::path work = dir_ / "work";
  expect_one_line_error(run_import(space_, work, from), 65,
                        {"EXR has no channel 'ViewLayer.GlossCol.B'", "Glossy Direct, Indirect and Color", "sample 2"});
  EXPECT_FALSE(fs::exists(work));
}

TEST_F(CyclesImport, ManifestWithoutASceneObjectWritesNothing) {
  const fs::path from = dir_ / "from";
  link_samples(from);
  ExrFile edited = read_exr(sample_file(cornell_dir(), 2));
  std::string& manifest = edited.parts[0].string_attributes.at("cryptomatte/542cafa/manifest");
  nlohmann::json json = nlohmann::json::parse(manifest);
  json.erase("ball");
  manifest = json.dump();
  fs::remove(sample_file(from, 2));
  write_exr(sample_file(from, 2), edited);

  const fs::path work = dir_ / "work";
  fs::create_directories(work);
  expect_one_line_error(run_import(space_, work, from), 65, {"Cryptomatte manifest has no object 'ball'", "sample 2"});
  EXPECT_TRUE(fs::is_empty(work));
}

TEST_F(CyclesImport, OtherBadInputWritesNothing) {
  const fs::path work = dir_ / "work";
  expect_one_line_error(run_import(space_, work, cornell_dir(), "--samples 0-8"), 64,
                        {"sample 8 is out of range (the space has 8 samples, 0-7)"});
  expect_one_line_error(run_import(space_, work, dir_ / "nowhere"), 65, {"no EXR for this sample", "sample 0"});
  expect_one_line_error(run_import(space_, work, cornell_dir(), "--pattern 'sample_{:q}.exr'"), 64, {"--pattern"});

  const fs::path from = dir_ / "from";
  link_samples(from);
  fs::remove(sample_file(from, 7));
  write_exr_rgba(sample_file(from, 7), Image(80, 60));
  expect_one_line_error(run_import(space_, work, from), 65,
                        {"image is 80x60, but the space's image is 160x120", "sample 7"});

  fs::remove(sample_file(from, 7));
  write_exr_rgba(sample_file(from, 7), Image(kWidth, kHeight));
  expect_one_line_error(run_import(space_, work, from), 65, {"not a layout import knows", "sample 7"});
  EXPECT_FALSE(fs::exists(work));
}

// The plain layout (docs/layers.md), built from sample 0's own Cryptomatte masks: objects with
// both layers, with one of them, and with none follow the documented rules.
TEST_F(CyclesImport, PlainLayoutFollowsItsRules) {
  const ExrFile cycles = read_exr(sample_file(cornell_dir(), 0));
  const ExrPart& source = cycles.parts[0];
  const std::vector<std::string> objects = {"floor",   "backwall", "leftwall", "rightwall",
                                            "ceiling", "ball",     "cube",     "lamp"};
  const std::vector<Image> masks = decode_cryptomatte_coverage(source, find_cryptomatte(source), objects);
  const Image combined = source.layer_rgba("ViewLayer.Combined", "RGB");

  ExrFile plain;
  ExrPart& part = plain.parts.emplace_back();
  part.add_layer("combined", combined, "RGB");
  const auto scaled = [&](const Image& mask, float f) {
    Image out(kWidth, kHeight);
    for (size_t i = 0; i < out.pixel_count(); ++i) out.pixels()[i] = f * mask.pixels()[i].r * combined.pixels()[i];
    return out;
  };
  for (size_t o = 0; o < objects.size(); ++o) part.add_layer(objects[o] + ".mask", masks[o], "Y");
  part.add_layer("floor.diffuse", scaled(masks[0], 0.25f), "RGB");  // diffuse only
  part.add_layer("ball.diffuse", scaled(masks[5], 0.5f), "RGB");    // both
  part.add_layer("ball.specular", scaled(masks[5], 0.5f), "RGB");
  part.add_layer("cube.specular", scaled(masks[6], 0.75f), "RGB");  // specular only
  const fs::path from = dir_ / "plain";
  fs::create_directories(from);
  for (int i = 0; i < kSamples; ++i) write_exr(sample_file(from, i), plain);

  const fs::path work = dir_ / "work";
  const CommandResult r = run_import(space_, work, from, "--samples 0");
  ASSERT_EQ(r.code, 0) << r.output;
  const GoldLayers layers = read_gold_layers(work / "samples/0/gold.exr");
  EXPECT_EQ(layers.attributes.at("source_layout"), "plain");
  const auto at = [&](const std::string& name) { return *layers.find(name); };
  double worst = 0.0;
  const auto near = [&](glm::vec4 a, glm::vec4 b) {
    for (int c = 0; c < 3; ++c) worst = std::max(worst, static_cast<double>(std::abs(a[c] - b[c])));
  };
  for (size_t i = 0; i < combined.pixel_count(); ++i) {
    const glm::vec4 c = combined.pixels()[i];
    const auto share = [&](size_t o) { return masks[o].pixels()[i].r * c; };
    near(at("floor").diffuse.pixels()[i], 0.25f * share(0));
    near(at("floor").specular.pixels()[i], 0.75f * share(0));
    near(at("ball").diffuse.pixels()[i], 0.5f * share(5));
    near(at("ball").specular.pixels()[i], 0.5f * share(5));
    near(at("cube").diffuse.pixels()[i], 0.25f * share(6));
    near(at("cube").specular.pixels()[i], 0.75f * share(6));
    near(at("backwall").diffuse.pixels()[i], share(1));
    near(at("backwall").specular.pixels()[i], glm::vec4(0.0f));
    glm::vec4 sum = layers.background.pixels()[i];
    for (const ObjectLayers& o : layers.objects) sum += o.diffuse.pixels()[i] + o.specular.pixels()[i];
    near(sum, c);
  }
  std::printf("plain layout: worst deviation from the documented rules %.3g\n", worst);
  EXPECT_LE(worst, 1e-5);
}

// The README's promise: a raster of the glTF camera, posed by the space, lines up with the
// Cycles images pixel for pixel. Compared as masks: raster object ids at pixel centres against
// Cryptomatte coverage ≥ 0.5.
class CyclesAlignment : public test::VulkanTest {
 protected:
  void SetUp() override {
    RAYFOLD_NEED_SHARED_SAMPLE(sample_file(cornell_dir(), 0));
    RAYFOLD_NEED_SHARED_SAMPLE(cornell_dir() / "cornell.gltf");
    VulkanTest::SetUp();
  }
  void TearDown() override {
    if (context_) VulkanTest::TearDown();
  }
};

TEST_F(CyclesAlignment, RasterOfTheGltfCameraMatchesCryptomatteMasks) {
  test::ScratchDir dir;
  ParameterSpace space = ParameterSpace::load(write_cornell_space(dir.path()));
  Scene scene = space.load_scene();
  ASSERT_EQ(space.sample_count(), static_cast<size_t>(kSamples));
  std::vector<std::string> names;
  for (const Object& o : scene.objects) names.push_back(o.name);

  std::map<std::string, double> min_iou;
  double min_pixel_agreement = 1.0;
  {
    gpu::SceneRaster raster(context(), scene);
    for (int i = 0; i < kSamples; ++i) {
      space.apply(scene, static_cast<size_t>(i));
      const Camera& camera = scene.cameras.at(static_cast<size_t>(space.camera_index()));
      const std::vector<uint32_t> ids = raster.render_object_ids(scene, camera, kWidth, kHeight);
      ASSERT_EQ(ids.size(), static_cast<size_t>(kWidth * kHeight));
      const ExrFile file = read_exr(sample_file(cornell_dir(), i));
      const ExrPart& part = file.parts.at(0);
      const std::vector<Image> coverage = decode_cryptomatte_coverage(part, find_cryptomatte(part), names);

      size_t agree = 0;
      for (size_t p = 0; p < ids.size(); ++p) {
        size_t best = 0;
        for (size_t o = 1; o < names.size(); ++o)
          if (coverage[o].pixels()[p].r > coverage[best].pixels()[p].r) best = o;
        agree += ids[p] == best + 1;
      }
      min_pixel_agreement = std::min(min_pixel_agreement, static_cast<double>(agree) / static_cast<double>(ids.size()));

      for (size_t o = 0; o < names.size(); ++o) {
        size_t both = 0, either = 0, cycles = 0;
        for (size_t p = 0; p < ids.size(); ++p) {
          const bool in_raster = ids[p] == o + 1;
          const bool in_cycles = coverage[o].pixels()[p].r >= 0.5f;
          both += in_raster && in_cycles;
          either += in_raster || in_cycles;
          cycles += in_cycles;
        }
        if (either == 0) continue;  // not visible in this sample
        const double iou = static_cast<double>(both) / static_cast<double>(either);
        std::printf("sample %d %-10s IoU %.4f (%zu Cryptomatte pixels)\n", i, names[o].c_str(), iou, cycles);
        EXPECT_GE(iou, 0.95) << "sample " << i << " object " << names[o];
        if (const auto [it, fresh] = min_iou.emplace(names[o], iou); !fresh) it->second = std::min(it->second, iou);
      }
    }
  }
  for (const auto& [name, iou] : min_iou) std::printf("minimum IoU %-10s %.4f\n", name.c_str(), iou);
  std::printf("minimum fraction of pixels whose raster id is the largest-coverage object: %.4f\n", min_pixel_agreement);
  EXPECT_GE(min_iou.size(), 6u);
  // Measured 0.9995 (the few disagreeing pixels straddle object edges); 0.99 allows twenty times
  // as many disagreeing pixels, still far fewer than a misplaced camera would give.
  EXPECT_GE(min_pixel_agreement, 0.99);
}

}  // namespace rayfold
