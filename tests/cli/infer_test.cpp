// `rayfold-compile infer` as a user runs it, after `render`, on a small scene written here: a
// diffuse floor, a glossy torus whose texture wraps in both dimensions, and a card behind the
// camera that no sample sees. Checks the report's figures, the texture files, resuming, and
// refusing a work directory without gold layers.

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/file_io.h"
#include "engine/image/exr_mipmap.h"
#include "tests/support/gltf_writer.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

std::string compile() { return test::program("rayfold-compile").string(); }

fs::path write_scene(const test::ScratchDir& dir) {
  test::GltfWriter w;
  json& doc = w.doc();
  doc["materials"] = {
      {{"name", "matte"},
       {"pbrMetallicRoughness",
        {{"baseColorFactor", {0.7, 0.6, 0.5, 1}}, {"metallicFactor", 0.0}, {"roughnessFactor", 1.0}}}},
      {{"name", "glossy"},
       {"pbrMetallicRoughness",
        {{"baseColorFactor", {0.3, 0.5, 0.8, 1}}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.35}}}}};
  const int floor = w.add_mesh(test::make_level_quad(1.5f, 0.0f), "floor");
  const int torus = w.add_mesh(test::make_torus(24, 12, 0.45f, 0.18f), "torus");
  const int card = w.add_mesh(test::make_level_quad(0.3f, 0.0f), "card");
  doc["meshes"][floor]["primitives"][0]["material"] = 0;
  doc["meshes"][torus]["primitives"][0]["material"] = 1;
  doc["meshes"][card]["primitives"][0]["material"] = 0;
  w.add_node({{"name", "floor"}, {"mesh", floor}});
  w.add_node({{"name", "torus"}, {"mesh", torus}, {"translation", {0, 0.18, 0}}});
  // Behind the camera, facing away: no sample of the orbit sees it.
  w.add_node({{"name", "card"}, {"mesh", card}, {"translation", {0, 1.0, 6.0}}});
  doc["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 0.7}, {"znear", 0.05}}}}};
  // 3 m out and 2 m up, looking down at the origin.
  w.add_node(
      {{"name", "camera"}, {"camera", 0}, {"translation", {0, 2.0, 3.0}}, {"rotation", {-0.2897, 0, 0, 0.9571}}});
  doc["extensionsUsed"] = {"KHR_lights_punctual"};
  // 8196 cd: 12 W/sr once divided by 683 lm/W (docs/layers.md, Units).
  doc["extensions"]["KHR_lights_punctual"]["lights"] = {
      {{"type", "point"}, {"intensity", 8196.0}, {"color", {1, 1, 1}}}};
  w.add_node(
      {{"name", "lamp"}, {"translation", {0.8, 2.2, 0.8}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  w.write_glb(dir / "scene.glb");
  std::ofstream(dir / "space.json") << R"({"version": 1, "scene": "scene.glb", "camera": "camera",
    "image": {"width": 64, "height": 48, "supersampling": 2}, "samples_per_pixel": 16, "block": [2, 2],
    "dimensions": [
      {"name": "view", "kind": "camera_orbit", "samples": 2, "center": [0, 0, 0], "axis": [0, 1, 0], "start_deg": -12, "end_deg": 12},
      {"name": "light", "kind": "light_pendulum", "samples": 2, "light": "lamp", "pivot": [0, 3, 0], "axis": [0, 0, 1], "amplitude_deg": 20}]})";
  return dir / "space.json";
}

class Infer : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::ScratchDir;
    space_ = write_scene(*dir_).string();
    work_ = (*dir_ / "work").string();
    // No assertion here: GoogleTest marks every test of a suite whose set-up fails as skipped,
    // and ctest counts those as skips, so the failure is recorded and SetUp reports it instead.
    const std::string render = compile() + " render " + space_ + " --work " + work_;
    const std::string infer = compile() + " infer " + space_ + " --work " + work_ + " --filter trilinear";
    for (const std::string& command : {render, infer})
      if (test::run_command(command, &setup_output_) != 0) {
        setup_output_ = command + "\n" + setup_output_;
        return;
      }
    try {
      report_ = json::parse(read_text_file(fs::path(work_) / "report.json"));
    } catch (const std::exception& e) {
      setup_output_ = std::string("report.json: ") + e.what();
      return;
    }
    ready_ = true;
  }
  static void TearDownTestSuite() { delete dir_; }

  void SetUp() override { ASSERT_TRUE(ready_) << "render + infer of the test scene failed:\n" << setup_output_; }

  static const json& layer(const std::string& object, const std::string& layer) {
    return report_.at("infer").at("objects").at(object).at(layer);
  }

  static inline test::ScratchDir* dir_ = nullptr;
  static inline std::string space_, work_;
  static inline json report_;
  static inline bool ready_ = false;
  static inline std::string setup_output_;
};

TEST_F(Infer, ReportsEveryLayerOfEverySeenObject) {
  const json& infer = report_.at("infer");
  EXPECT_EQ(infer.at("samples").get<int>(), 4);
  EXPECT_EQ(infer.at("inferred").get<int>(), 4);
  EXPECT_EQ(infer.at("filter").get<std::string>(), "trilinear");
  EXPECT_GT(infer.at("seconds_per_sample").at("capture").get<double>(), 0.0);
  EXPECT_GT(infer.at("seconds_per_sample").at("solve").get<double>(), 0.0);
  EXPECT_GT(infer.at("fraction_of_gold_render").get<double>(), 0.0);
  for (const char* object : {"floor", "torus"})
    for (const char* name : {"diffuse", "specular"}) {
      const json& l = layer(object, name);
      SCOPED_TRACE(std::string(object) + "." + name);
      // Trilinear whatever the texture size: 18 renderings a level phase some pixel reads (three
      // probes to a pass), one to tell which; 24 a phase when v wraps.
      const double renderings = l.at("renderings_per_sample").get<double>();
      EXPECT_GE(renderings, 1.0 + 18.0);
      EXPECT_LE(renderings, 1.0 + 3 * (std::string(object) == "floor" ? 18.0 : 24.0));
      EXPECT_GT(l.at("cg_iterations").get<double>(), 0.0);
      for (const char* method : {"least_squares", "forward_mapping", "raytraced_texture"})
        EXPECT_TRUE(std::isfinite(l.at("psnr_db").at(method).get<double>())) << method;  // none is exact here
    }
  // The diffuse layer is solved once per light position from both viewpoints, the specular
  // layer once per sample.
  EXPECT_EQ(layer("floor", "diffuse").at("solves").get<int>(), 2);
  EXPECT_EQ(layer("floor", "specular").at("solves").get<int>(), 4);
}

TEST_F(Infer, LeastSquaresBeatsBothBaselinesOnTheMatteFloor) {
  const json& psnr = layer("floor", "diffuse").at("psnr_db");
  const double ls = psnr.at("least_squares").get<double>();
  // A smooth, diffusely lit floor at 16 paths per pixel: the fit is limited by the gold noise.
  EXPECT_GT(ls, 25.0);
  EXPECT_GT(ls, psnr.at("forward_mapping").get<double>());
  EXPECT_GT(ls, psnr.at("raytraced_texture").get<double>());
}

TEST_F(Infer, AnObjectNoSampleSeesGetsANoteAndNoTexture) {
  const json& infer = report_.at("infer");
  EXPECT_FALSE(infer.at("objects").contains("card"));
  bool noted = false;
  for (const json& note : infer.at("notes"))
    noted |= note.get<std::string>().find("'card' is seen by no sample") != std::string::npos;
  EXPECT_TRUE(noted) << infer.at("notes").dump();
  for (int s = 0; s < 4; ++s) {
    const fs::path textures = fs::path(work_) / "samples" / std::to_string(s) / "textures";
    EXPECT_FALSE(fs::exists(textures / "card.diffuse.exr"));
    EXPECT_TRUE(fs::exists(textures / "floor.diffuse.exr"));
    EXPECT_TRUE(fs::exists(textures / "torus.specular.exr"));
  }
}

TEST_F(Infer, TexturesAreFiniteMipPyramidsSharedAcrossTheViewsOfADiffuseGroup) {
  const fs::path samples = fs::path(work_) / "samples";
  const MipmapExr t = read_mipmap_exr(samples / "0" / "textures" / "floor.diffuse.exr");
  ASSERT_FALSE(t.levels.empty());
  const int w = t.levels[0].width(), h = t.levels[0].height();
  EXPECT_EQ(w & (w - 1), 0) << "power of two";
  EXPECT_EQ(t.levels.size(), size_t(std::log2(std::max(w, h))) + 1);
  EXPECT_EQ(t.attributes.at("object"), "floor");
  for (const Image& level : t.levels)
    for (const glm::vec4& p : level.pixels())
      ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
  // Samples 0 and 1 differ only in the viewpoint: one diffuse solve serves both.
  const MipmapExr other = read_mipmap_exr(samples / "1" / "textures" / "floor.diffuse.exr");
  ASSERT_EQ(other.levels.size(), t.levels.size());
  for (size_t l = 0; l < t.levels.size(); ++l)
    EXPECT_TRUE(std::equal(t.levels[l].pixels().begin(), t.levels[l].pixels().end(), other.levels[l].pixels().begin()));
}

TEST_F(Infer, SecondRunSkipsEverythingAndKeepsTheFiles) {
  const fs::path texture = fs::path(work_) / "samples" / "3" / "textures" / "torus.specular.exr";
  const auto before = fs::last_write_time(texture);
  std::string output;
  ASSERT_EQ(test::run_command(compile() + " infer " + space_ + " --work " + work_ + " --filter trilinear", &output), 0)
      << output;
  const json report = json::parse(read_text_file(fs::path(work_) / "report.json"));
  EXPECT_EQ(report["infer"]["skipped"].get<int>(), 4);
  EXPECT_EQ(report["infer"]["inferred"].get<int>(), 0);
  EXPECT_EQ(fs::last_write_time(texture), before);
  // The figures survive a run that only skipped.
  EXPECT_EQ(report["infer"]["objects"], report_["infer"]["objects"]);
}

// Bilinear filtering reads level 0 alone, so only level 0 is solved; the file still holds the
// whole chain, rebuilt below it by the 2×2 box that encode and the player rebuild with.
TEST_F(Infer, BilinearTexturesAreLevelZeroWithTheChainRebuiltBelowIt) {
  const test::ScratchDir dir;
  const fs::path work = dir / "work";
  fs::copy(work_, work, fs::copy_options::recursive);
  fs::remove_all(work / "blocks");
  for (const auto& sample : fs::directory_iterator(work / "samples")) fs::remove_all(sample.path() / "textures");
  std::string output;
  ASSERT_EQ(test::run_command(compile() + " infer " + space_ + " --work " + work.string() +
                                  " --filter bilinear --no-baselines",
                              &output),
            0)
      << output;
  const json report = json::parse(read_text_file(work / "report.json"));
  EXPECT_EQ(report["infer"]["filter"].get<std::string>(), "bilinear");
  const MipmapExr t = read_mipmap_exr(work / "samples" / "0" / "textures" / "floor.diffuse.exr");
  ASSERT_GE(t.levels.size(), 2u);
  const int w = t.levels[0].width(), h = t.levels[0].height();
  EXPECT_EQ(t.levels.size(), size_t(std::log2(std::max(w, h))) + 1);
  // Texel (0, 0) of level 1 is the mean of the 2×2 texels of level 0 above it (the floor's used
  // region starts at the corner and spans more than one texel), to float rounding.
  const glm::vec4 mean =
      0.25f * (t.levels[0].at(0, 0) + t.levels[0].at(1, 0) + t.levels[0].at(0, 1) + t.levels[0].at(1, 1));
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(t.levels[1].at(0, 0)[c], mean[c], 1e-6f * std::max(1.0f, std::abs(mean[c])));
}

TEST(InferInput, RefusesAWorkDirectoryWithoutGoldLayersAndWritesNothing) {
  test::ScratchDir dir;
  const std::string space = write_scene(dir).string();
  const fs::path work = dir / "empty";
  std::string output;
  const int code = test::run_command(compile() + " infer " + space + " --work " + work.string(), &output);
  EXPECT_EQ(code, 65) << output;
  EXPECT_NE(output.find("sample 0 has no gold layers"), std::string::npos) << output;
  EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << output;
  EXPECT_FALSE(fs::exists(work));
}

}  // namespace
}  // namespace rayfold
