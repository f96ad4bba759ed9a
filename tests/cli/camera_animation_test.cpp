// A camera animation is a change of viewpoint: the tiny demo space compiled twice, once with
// its camera_orbit and once with a glTF animation of the camera through the very same poses.
// Both must form the same diffuse groups (one diffuse solve per light position), infer the same
// textures and code packs of the same size.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "engine/codec/rfpack.h"
#include "engine/core/file_io.h"
#include "engine/image/exr_mipmap.h"
#include "engine/scene/parameter_space.h"
#include "tests/support/test_content.h"
#include "tests/support/test_paths.h"
#include "tests/support/tiny_space.h"

namespace rayfold {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kViews = 4, kLights = 2;

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

uint32_t u32_at(const std::string& s, size_t at) {
  uint32_t v;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}

std::string u32(uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); }

// demo.glb with one more animation, "tiny_orbit": the camera at each view of the tiny space's
// camera_orbit, one key per second, so sampling it at 4 evenly spaced times gives those poses.
fs::path animated_demo(const std::string& orbit_space) {
  const fs::path out = test::binary_dir() / "test-cache" / "camera-animation-demo.glb";
  fs::create_directories(out.parent_path());
  ParameterSpace space = ParameterSpace::parse(orbit_space, "/", "orbit space");
  Scene scene = space.load_scene();
  const int camera = scene.cameras.at(size_t(space.camera_index())).node;
  std::vector<float> times, translations, rotations;
  for (int v = 0; v < kViews; ++v) {
    space.apply(scene, size_t(v));  // light 0: the orbit alone places the camera
    const glm::mat4& world = scene.nodes[size_t(camera)].world;
    const glm::quat q = glm::normalize(glm::quat_cast(glm::mat3(world)));
    times.push_back(float(v));
    for (int i = 0; i < 3; ++i) translations.push_back(world[3][i]);
    for (float c : {q.x, q.y, q.z, q.w}) rotations.push_back(c);
  }

  const std::string glb = read_bytes(test::source_dir() / "assets/demo/demo.glb");
  const uint32_t json_size = u32_at(glb, 12);
  json doc = json::parse(glb.substr(20, json_size));
  std::string bin = glb.substr(20 + json_size + 8, u32_at(glb, 20 + json_size));
  const auto add = [&](const std::vector<float>& values, const char* type, size_t count) {
    const size_t offset = bin.size();
    bin.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float));
    doc["bufferViews"].push_back(
        {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", values.size() * sizeof(float)}});
    json accessor = {{"bufferView", doc["bufferViews"].size() - 1},
                     {"componentType", 5126},
                     {"count", count},
                     {"type", type}};
    if (std::string(type) == "SCALAR") accessor["min"] = {values.front()}, accessor["max"] = {values.back()};
    doc["accessors"].push_back(accessor);
    return doc["accessors"].size() - 1;
  };
  const size_t t = add(times, "SCALAR", kViews), p = add(translations, "VEC3", kViews),
               r = add(rotations, "VEC4", kViews);
  doc["buffers"][0]["byteLength"] = bin.size();
  doc["animations"].push_back({{"name", "tiny_orbit"},
                               {"samplers",
                                {{{"input", t}, {"output", p}, {"interpolation", "LINEAR"}},
                                 {{"input", t}, {"output", r}, {"interpolation", "LINEAR"}}}},
                               {"channels",
                                {{{"sampler", 0}, {"target", {{"node", camera}, {"path", "translation"}}}},
                                 {{"sampler", 1}, {"target", {{"node", camera}, {"path", "rotation"}}}}}}});
  std::string text = doc.dump();
  while (text.size() % 4) text += ' ';
  while (bin.size() % 4) bin += '\0';
  const uint32_t total = uint32_t(12 + 8 + text.size() + 8 + bin.size());
  std::ofstream(out, std::ios::binary) << "glTF" << u32(2) << u32(total) << u32(uint32_t(text.size())) << "JSON" << text
                                       << u32(uint32_t(bin.size())) << std::string("BIN\0", 4) << bin;
  return out;
}

// The tiny space with its orbit replaced by the animation (and the animated scene).
std::string animated_space(const std::string& orbit_space, const fs::path& scene) {
  json doc = json::parse(orbit_space);
  doc["scene"] = scene.string();
  doc["dimensions"][0] = {{"name", "view"}, {"kind", "animation"}, {"samples", kViews}, {"animation", "tiny_orbit"}};
  return doc.dump(2);
}

// The animated space inferred and encoded from the orbit side's own gold frames (copied), so
// the two differ in nothing but how the viewpoint is given; built once under a lock, redone
// when the orbit side or the compiler changes.
test::CachedWork animated_work(const test::TestContent& orbit) {
  const fs::path root = test::binary_dir() / "test-cache";
  test::FileLock lock(root / "camera-animation.lock");
  const std::string orbit_space = read_text_file(orbit.space);
  const std::string space_text = animated_space(orbit_space, animated_demo(orbit_space));
  test::CachedWork w{root / "camera-animation",
                     root / "camera-animation" / "space.json",
                     root / "camera-animation" / "work",
                     false,
                     {}};
  const std::vector<std::string> stages = {" infer " + w.space.string() + " --work " + w.work.string(),
                                           " encode " + w.space.string() + " --work " + w.work.string() +
                                               " --ratio 16 -o " + (w.dir / "content.rfpack").string()};
  std::string inputs = space_text + "\n" + read_text_file(orbit.pack.parent_path() / "stamp.txt");
  for (const std::string& stage : stages) inputs += stage + "\n";
  const std::string stamp = test::compiler_stamp(inputs);
  if (fs::exists(w.dir / "stamp.txt") && read_text_file(w.dir / "stamp.txt") == stamp) {
    w.ready = true;
    return w;
  }
  fs::remove_all(w.dir);
  for (const auto& sample : fs::directory_iterator(orbit.work / "samples")) {
    const fs::path to = w.work / "samples" / sample.path().filename();
    fs::create_directories(to);
    for (const char* file : {"gold.exr", "gold.key"}) fs::copy_file(sample.path() / file, to / file);
  }
  std::ofstream(w.space) << space_text;
  const std::string compile = test::program("rayfold-compile").string();
  for (const std::string& stage : stages)
    if (test::run_command(compile + stage, &w.output) != 0) {
      w.output = compile + stage + "\n" + w.output;
      return w;
    }
  std::ofstream(w.dir / "stamp.txt") << stamp;
  w.ready = true;
  return w;
}

class CameraAnimation : public testing::Test {
 protected:
  // The orbit side is the player tests' compiled tiny space (shared, built once).
  static void SetUpTestSuite() {
    std::string error;
    const test::TestContent made = test::test_content(&error);
    orbit_ = {made.pack.parent_path(), made.space, made.work, !made.pack.empty(), error};
    if (orbit_.ready) animated_ = animated_work(made);
  }
  // A failed compile fails every test here rather than skipping the suite.
  void SetUp() override {
    ASSERT_TRUE(orbit_.ready) << "compiling the orbit space failed:\n" << orbit_.output;
    ASSERT_TRUE(animated_.ready) << "compiling the animated space failed:\n" << animated_.output;
  }
  static json infer_report(const test::CachedWork& w) {
    return json::parse(read_text_file(w.work / "report.json")).at("infer");
  }

  static inline test::CachedWork orbit_, animated_;
};

TEST_F(CameraAnimation, SpaceCallsTheCameraAnimationAViewpointDimension) {
  std::string output;
  ASSERT_EQ(test::run_command(test::program("rayfold-compile").string() + " space " + animated_.space.string(),
                              &output),
            0)
      << output;
  EXPECT_NE(output.find("dimension 0 'view': animation 4 samples over [0, 3], block 2, viewpoint"), std::string::npos)
      << output;
  EXPECT_NE(output.find("dimension 1 'light': light_pendulum 2 samples"), std::string::npos) << output;
}

TEST_F(CameraAnimation, FormsTheSameDiffuseGroupsAsTheOrbit) {
  const json orbit = infer_report(orbit_), animated = infer_report(animated_);
  for (const auto& [object, layers] : orbit.at("objects").items()) {
    SCOPED_TRACE(object);
    ASSERT_TRUE(animated.at("objects").contains(object));
    // One diffuse solve per light position and block from all its views; specular per sample.
    EXPECT_EQ(animated["objects"][object]["diffuse"]["solves"], layers["diffuse"]["solves"]);
    EXPECT_EQ(animated["objects"][object]["specular"]["solves"], layers["specular"]["solves"]);
    EXPECT_LT(animated["objects"][object]["diffuse"]["solves"].get<int>(),
              animated["objects"][object]["specular"]["solves"].get<int>());
  }
}

TEST_F(CameraAnimation, InfersTheSameTextures) {
  size_t compared = 0;
  double worst = 0, squared = 0, values = 0, energy = 0;
  for (int s = 0; s < kViews * kLights; ++s)
    for (const auto& entry : fs::directory_iterator(orbit_.work / "samples" / std::to_string(s) / "textures")) {
      const fs::path other = animated_.work / "samples" / std::to_string(s) / "textures" / entry.path().filename();
      ASSERT_TRUE(fs::exists(other)) << other;
      if (entry.path().extension() != ".exr") continue;
      const MipmapExr a = read_mipmap_exr(entry.path()), b = read_mipmap_exr(other);
      ASSERT_EQ(a.levels.size(), b.levels.size()) << entry.path();
      ASSERT_EQ(a.levels[0].pixel_count(), b.levels[0].pixel_count()) << entry.path();
      for (size_t p = 0; p < a.levels[0].pixel_count(); ++p)
        for (int c = 0; c < 3; ++c) {
          const double d = double(a.levels[0].pixels()[p][c]) - double(b.levels[0].pixels()[p][c]);
          worst = std::max(worst, std::abs(d));
          squared += d * d;
          energy += double(a.levels[0].pixels()[p][c]) * a.levels[0].pixels()[p][c];
          values += 1;
        }
      ++compared;
    }
  EXPECT_GT(compared, size_t{kViews * kLights * 4});
  const double relative_rms = std::sqrt(squared / std::max(energy, 1e-30));
  std::printf("textures compared %zu, largest texel difference %.3g, RMS difference / RMS value %.3g\n", compared,
              worst, relative_rms);
  // The animation's poses equal the orbit's only to float rounding (a matrix turned into a
  // quaternion and back), which moves a few silhouette rows; texels no pixel constrains are set
  // by the regularization only to the solver's tolerance. Measured: RMS difference 2.0% of the
  // RMS texel (largest 0.81, in such texels). What the textures show must agree closely:
  EXPECT_LT(relative_rms, 0.05);
  const json orbit = infer_report(orbit_), animated = infer_report(animated_);
  for (const auto& [object, layers] : orbit.at("objects").items())
    for (const char* layer : {"diffuse", "specular"}) {
      const json& a = layers.at(layer).at("psnr_db").at("least_squares");
      const json& b = animated.at("objects").at(object).at(layer).at("psnr_db").at("least_squares");
      if (a.is_null() || b.is_null()) {
        EXPECT_EQ(a.is_null(), b.is_null()) << object << "." << layer;
        continue;
      }
      // Each layer's fit to its gold layer, through the rendering matrices: the same within 0.05 dB.
      EXPECT_NEAR(b.get<double>(), a.get<double>(), 0.05) << object << "." << layer;
    }
}

TEST_F(CameraAnimation, CodesAPackOfTheSameSize) {
  const double orbit = double(fs::file_size(orbit_.dir / "content.rfpack"));
  const double animated = double(fs::file_size(animated_.dir / "content.rfpack"));
  const codec::Rfpack a = codec::Rfpack::open(orbit_.dir / "content.rfpack");
  const codec::Rfpack b = codec::Rfpack::open(animated_.dir / "content.rfpack");
  // The scene chunk differs by the added animation; the counted bytes must agree within 1%.
  const double counted_a = orbit - double(a.scene_glb().size()) - double(a.space_json().size());
  const double counted_b = animated - double(b.scene_glb().size()) - double(b.space_json().size());
  EXPECT_NEAR(counted_b / counted_a, 1.0, 0.01) << counted_a << " vs " << counted_b << " bytes";
  // And the played frames are as good: encode's evaluation of both packs within 0.2 dB. The
  // codec's choices (which levels a pyramid keeps, each quantizer) are discontinuous in the
  // textures, which differ by the poses' rounding: measured 0.10 dB apart at 19.1-19.2 dB on one
  // machine (AVX-512, where Embree and llvmpipe take other code paths) and less on another.
  const double psnr_a =
      json::parse(read_text_file(orbit_.work / "report.json")).at("encode").at("psnr_db").get<double>();
  const double psnr_b =
      json::parse(read_text_file(animated_.work / "report.json")).at("encode").at("psnr_db").get<double>();
  EXPECT_NEAR(psnr_b, psnr_a, 0.2);
}

}  // namespace
}  // namespace rayfold
