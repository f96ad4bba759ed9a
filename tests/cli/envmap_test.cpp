// `rayfold-compile envmap` as a user runs it, after `render`, on a small scene written here: a
// mirror ball on a matte floor (its near object), and a card behind the camera that no sample
// sees, listed as a reflector too. Checks the cube maps written, the report's figures and notes,
// resuming, and the bad input the stage refuses with one line.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "engine/core/file_io.h"
#include "engine/image/cube_map.h"
#include "engine/image/exr.h"
#include "tests/support/gltf_writer.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

std::string compile() { return test::program("rayfold-compile").string(); }

test::TestMesh sphere(float radius, int segments, int rings) {
  test::TestMesh m;
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i <= segments; ++i) {
      const float theta = std::numbers::pi_v<float> * float(j) / float(rings);
      const float phi = 2.0f * std::numbers::pi_v<float> * float(i) / float(segments);
      const glm::vec3 n(std::sin(theta) * std::cos(phi), std::cos(theta), -std::sin(theta) * std::sin(phi));
      m.positions.push_back(radius * n);
      m.normals.push_back(n);
      m.uvs.emplace_back(float(i) / float(segments), float(j) / float(rings));
    }
  const auto at = [&](int i, int j) { return uint32_t(j * (segments + 1) + i); };
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i)
      for (uint32_t v : {at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)})
        m.indices.push_back(v);
  return m;
}

// `envmap` is the space's field, spliced in as JSON.
fs::path write_scene(const fs::path& dir, const std::string& envmap) {
  test::GltfWriter w;
  json& doc = w.doc();
  doc["materials"] = {
      {{"name", "matte"},
       {"pbrMetallicRoughness",
        {{"baseColorFactor", {0.7, 0.6, 0.5, 1}}, {"metallicFactor", 0.0}, {"roughnessFactor", 1.0}}}},
      {{"name", "chrome"},
       {"pbrMetallicRoughness",
        {{"baseColorFactor", {0.95, 0.93, 0.9, 1}}, {"metallicFactor", 1.0}, {"roughnessFactor", 0.0}}}}};
  const int floor = w.add_mesh(test::make_level_quad(1.5f, 0.0f), "floor");
  const int ball = w.add_mesh(sphere(0.4f, 32, 16), "ball");
  const int ring = w.add_mesh(test::make_torus(32, 16, 0.3f, 0.12f), "ring");
  const int card = w.add_mesh(test::make_level_quad(0.3f, 0.0f), "card");
  // A backdrop for the distant layer: a wall behind the ball and a wall behind the camera, both
  // vertical, facing the ball.
  test::TestMesh back;
  back.positions = {{-3, 0, 0}, {3, 0, 0}, {3, 3, 0}, {-3, 3, 0}};
  back.normals.assign(4, {0, 0, 1});
  back.uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  back.indices = {0, 1, 2, 0, 2, 3};
  const int wall = w.add_mesh(back, "wall");
  doc["meshes"][floor]["primitives"][0]["material"] = 0;
  doc["meshes"][ball]["primitives"][0]["material"] = 1;
  doc["meshes"][ring]["primitives"][0]["material"] = 1;
  doc["meshes"][card]["primitives"][0]["material"] = 0;
  doc["meshes"][wall]["primitives"][0]["material"] = 0;
  w.add_node({{"name", "floor"}, {"mesh", floor}});
  w.add_node({{"name", "ball"}, {"mesh", ball}, {"translation", {0, 0.4, 0}}});
  // A chrome ring beside it, stood up to face the camera: its inner side sees itself.
  w.add_node(
      {{"name", "ring"}, {"mesh", ring}, {"translation", {0.75, 0.45, 0.2}}, {"rotation", {0.7071, 0, 0, 0.7071}}});
  w.add_node({{"name", "card"}, {"mesh", card}, {"translation", {0, 1.0, 6.0}}});
  w.add_node({{"name", "back_wall"}, {"mesh", wall}, {"translation", {0, 0, -1.5}}});
  w.add_node({{"name", "front_wall"}, {"mesh", wall}, {"translation", {0, 0, 3.5}}, {"rotation", {0, 1, 0, 0}}});
  doc["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 0.7}, {"znear", 0.05}}}}};
  w.add_node(
      {{"name", "camera"}, {"camera", 0}, {"translation", {0, 1.2, 2.0}}, {"rotation", {-0.2588, 0, 0, 0.9659}}});
  doc["extensionsUsed"] = {"KHR_lights_punctual"};
  doc["extensions"]["KHR_lights_punctual"]["lights"] = {
      {{"type", "point"}, {"intensity", 8196.0}, {"color", {1, 1, 1}}}};
  w.add_node(
      {{"name", "lamp"}, {"translation", {0.8, 2.2, 0.8}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  fs::create_directories(dir);
  w.write_glb(dir / "scene.glb");
  std::ofstream(dir / "space.json") << R"({"version": 1, "scene": "scene.glb", "camera": "camera",
    "image": {"width": 64, "height": 48, "supersampling": 2}, "samples_per_pixel": 16,
    "envmap": )" << envmap << R"(,
    "dimensions": [
      {"name": "view", "kind": "camera_orbit", "samples": 2, "center": [0, 0, 0], "axis": [0, 1, 0], "start_deg": -12, "end_deg": 12}]})";
  return dir / "space.json";
}

int run(const std::string& args, std::string* output) { return test::run_command(compile() + " " + args, output); }

class Envmap : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::ScratchDir;
    space_ = write_scene(dir_->path(), R"([{"object": "ball", "near": ["floor"]}, "ring", "card"])").string();
    work_ = (*dir_ / "work").string();
    for (const std::string stage : {"render", "envmap"})
      if (run(stage + " " + space_ + " --work " + work_, &setup_output_) != 0) {
        setup_output_ = stage + ":\n" + setup_output_;
        return;
      }
    ready_ = true;
  }
  static void TearDownTestSuite() { delete dir_; }
  void SetUp() override { ASSERT_TRUE(ready_) << "render + envmap of the test scene failed:\n" << setup_output_; }

  static json report() { return json::parse(read_text_file(fs::path(work_) / "report.json")); }

  static inline test::ScratchDir* dir_ = nullptr;
  static inline std::string space_, work_;
  static inline bool ready_ = false;
  static inline std::string setup_output_;
};

}  // namespace

TEST_F(Envmap, WritesEachSamplesCubeMapsAndReportsTheirFit) {
  for (int s = 0; s < 2; ++s) {
    const fs::path dir = fs::path(work_) / "samples" / std::to_string(s) / "envmap";
    const CubeMapExr distant = read_cube_map_exr(dir / "ball.distant.exr");
    const CubeMapExr local = read_cube_map_exr(dir / "ball.local.exr");
    // The image is 48 pixels high: distant faces of 16 texels, local ones of 8, every level.
    EXPECT_EQ(distant.size(), 16u);
    EXPECT_EQ(distant.levels.size(), 5u);
    EXPECT_EQ(distant.levels[0].height(), 96);
    EXPECT_EQ(local.size(), 8u);
    EXPECT_EQ(distant.attributes.at("layer"), "distant");
    EXPECT_NE(distant.attributes.at("impostor").find("\"box\""), std::string::npos);
    EXPECT_NE(local.attributes.at("impostor").find("\"ellipsoid\""), std::string::npos);
    EXPECT_FALSE(fs::exists(dir / "card.distant.exr")) << "no sample sees the card";
  }
  const json section = report().at("envmap");
  EXPECT_EQ(section.at("samples").get<int>(), 2);
  const json& ball = section.at("reflectors").at("ball");
  EXPECT_EQ(ball.at("seen_samples").get<int>(), 2);
  EXPECT_EQ(ball.at("near"), json::array({"floor"}));
  EXPECT_GT(ball.at("rows").get<int>(), 200);
  EXPECT_EQ(ball.at("impostors").at("local").at("shape"), "ellipsoid");
  EXPECT_EQ(ball.at("impostors").at("distant").at("shape"), "box");
  const double distant = ball.at("psnr_db").at("distant").get<double>();
  const double specular = ball.at("psnr_db").at("specular_from_maps").get<double>();
  std::printf("ball: distant map %.2f dB on its rows, local %.2f dB, specular from the maps %.2f dB\n", distant,
              ball.at("psnr_db").at("local").get<double>(), specular);
  // The maps have more texels than rows; the pyramidal term holds them smooth rather than
  // fitting their own rows' noise (docs/benchmarks.md), so they fit those rows to about 30 dB.
  // The specular layer they make is held to the noise of two 16-sample estimates of one light.
  EXPECT_GT(distant, 26.0);
  EXPECT_GT(specular, 20.0);
  EXPECT_FALSE(ball.at("hull_split").get<bool>()) << "near objects are local: the hull sees them too";
  EXPECT_EQ(ball.at("local_rows"), ball.at("rows"));
  // The ring alone is its local layer: pixels of its hull's triangles see none of it and are
  // left to the distant map; its inner side is off the hull and keeps the local map.
  const json& ring = section.at("reflectors").at("ring");
  EXPECT_TRUE(ring.at("hull_split").get<bool>());
  EXPECT_GT(ring.at("local_rows").get<int>(), 10);
  EXPECT_LT(ring.at("local_rows").get<int>(), ring.at("rows").get<int>() * 3 / 4);
  std::printf("ring: %d of %d rows off its hull constrain the local map\n", ring.at("local_rows").get<int>(),
              ring.at("rows").get<int>());
  EXPECT_EQ(section.at("reflectors").at("card").at("seen_samples").get<int>(), 0);
  const std::string notes = section.at("notes").dump();
  EXPECT_NE(notes.find("reflector 'card' covers no pixel enough at any sample: it has no maps"), std::string::npos)
      << notes;
}

TEST_F(Envmap, UpToDateSamplesAreSkipped) {
  const auto written = fs::last_write_time(fs::path(work_) / "samples/1/envmap/ball.distant.exr");
  std::string output;
  ASSERT_EQ(run("envmap " + space_ + " --work " + work_, &output), 0) << output;
  EXPECT_EQ(fs::last_write_time(fs::path(work_) / "samples/1/envmap/ball.distant.exr"), written);
  EXPECT_EQ(report().at("envmap").at("skipped").get<int>(), 2);
}

TEST_F(Envmap, AGoldFileMissingAReflectionChannelIsOneLineAndWritesNothingForItsSample) {
  const fs::path work = *dir_ / "broken";
  fs::copy(work_, work, fs::copy_options::recursive);
  fs::remove_all(work / "samples/1/envmap");
  fs::remove_all(work / "samples/0/envmap");
  ExrFile gold = read_exr(work / "samples/1/gold.exr");
  std::erase_if(gold.parts[0].channels, [](const ExrChannel& c) { return c.name == "ball.local.A"; });
  write_exr(work / "samples/1/gold.exr", gold);
  std::string output;
  EXPECT_EQ(run("envmap " + space_ + " --work " + work.string(), &output), 65) << output;
  // Progress lines may come first (sample 0 is done before sample 1 is read); the error is one line.
  const size_t last = output.rfind('\n', output.size() - 2);
  const std::string error = output.substr(last == std::string::npos ? 0 : last + 1);
  EXPECT_EQ(error.rfind("rayfold-compile: error: ", 0), 0u) << output;
  EXPECT_EQ(std::count(output.begin(), output.end(), ':') - std::count(error.begin(), error.end(), ':'),
            std::count(output.begin(), output.end(), '\n') - 1)
      << "every line before the error is a progress line";
  EXPECT_NE(error.find("gold layers have no channel 'ball.local.A'"), std::string::npos) << output;
  EXPECT_NE(error.find((work / "samples/1/gold.exr").string()), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(work / "samples/1/envmap")) << "nothing of the bad sample is written";
  EXPECT_TRUE(fs::exists(work / "samples/0/envmap/envmap.key")) << "the sample before it is whole";
}

TEST(EnvmapInput, AReflectorThatIsNotInTheSceneFailsBeforeAnythingIsWritten) {
  test::ScratchDir dir;
  const fs::path space = write_scene(dir.path(), R"(["ball", "teapot"])");
  std::string output;
  EXPECT_EQ(run("envmap " + space.string() + " --work " + (dir / "work").string(), &output), 65) << output;
  EXPECT_EQ(std::count(output.begin(), output.end(), '\n'), 1) << output;
  EXPECT_NE(output.find("field 'envmap': reflector 'teapot' is not an object of the scene"), std::string::npos)
      << output;
  EXPECT_FALSE(fs::exists(dir / "work"));
}

}  // namespace rayfold
