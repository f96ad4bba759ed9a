// What a user's own scene brings that the demo does not, compiled end to end through the
// programs: a `.gltf` with side-car files (a .bin and a PNG texture) and the same scene with
// everything embedded as data: URIs, and a camera that pans so one object leaves the frame for
// part of its block. `all` must succeed, the unseen samples must cost no texture bytes, the
// player must draw what the reference raster draws, and infer must warn once per object.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include <nlohmann/json.hpp>

#include "engine/codec/content_raster.h"
#include "engine/codec/laplacian_pyramid.h"
#include "engine/codec/texture_decoder.h"
#include "engine/core/file_io.h"
#include "engine/image/png.h"
#include "engine/scene/parameter_space.h"
#include "player/player.h"
#include "tests/support/gltf_writer.h"
#include "tests/support/test_paths.h"
#include "tests/support/vulkan_fixture.h"

namespace rayfold::player {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

std::string compile() { return test::program("rayfold-compile").string(); }

test::TestMesh quad(glm::vec3 origin, glm::vec3 u, glm::vec3 v, glm::vec3 normal) {
  test::TestMesh m;
  m.positions = {origin, origin + u, origin + u + v, origin + v};
  m.normals.assign(4, normal);
  m.uvs = {{0, 1}, {1, 1}, {1, 0}, {0, 0}};
  m.indices = {0, 1, 2, 0, 2, 3};
  return m;
}

std::string base64(std::string_view bytes) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t v = uint32_t(uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) v |= uint32_t(uint8_t(bytes[i + 1])) << 8;
    if (i + 2 < bytes.size()) v |= uint32_t(uint8_t(bytes[i + 2]));
    out += digits[(v >> 18) & 63];
    out += digits[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? digits[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? digits[v & 63] : '=';
  }
  return out;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// The camera stands at (0, 1.2, 3) looking along -Z; the space pans it about its own position
// through -30°, -10°, 10°, 30°. The post stands 28° to the right, inside the ±22° horizontal
// field of view at the two right-hand pans only, so it is unseen at half of its block.
void write_scene(const fs::path& dir) {
  test::GltfWriter w;
  json& doc = w.doc();
  Image stripes(16, 16);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      stripes.at(x, y) = (x / 4) % 2 ? glm::vec4(0.9f, 0.3f, 0.2f, 1) : glm::vec4(0.2f, 0.4f, 0.9f, 1);
  write_png(dir / "stripes.png", stripes, PngEncoding::Linear);
  doc["images"] = {{{"uri", "stripes.png"}}};
  doc["textures"] = {{{"source", 0}}};
  doc["materials"] = {
      {{"name", "painted"},
       {"pbrMetallicRoughness",
        {{"baseColorTexture", {{"index", 0}}}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.6}}}},
      {{"name", "matte"},
       {"pbrMetallicRoughness",
        {{"baseColorFactor", {0.7, 0.65, 0.6, 1}}, {"metallicFactor", 0.0}, {"roughnessFactor", 1.0}}}}};
  // The post first: objects alternate between the staggered block grids, and grid 0 holds the
  // whole view range in one block.
  const int post = w.add_mesh(quad({-0.25f, 0.0f, 0.0f}, {0.5f, 0, 0}, {0, 1.0f, 0}, {0, 0, 1}), "post");
  const int floor = w.add_mesh(quad({-4, 0, 3.5f}, {8, 0, 0}, {0, 0, -8}, {0, 1, 0}), "floor");
  doc["meshes"][post]["primitives"][0]["material"] = 0;
  doc["meshes"][floor]["primitives"][0]["material"] = 1;
  w.add_node({{"name", "post"}, {"mesh", post}, {"translation", {1.6, 0.0, 0.0}}});
  w.add_node({{"name", "floor"}, {"mesh", floor}});
  doc["cameras"] = {
      {{"type", "perspective"}, {"perspective", {{"yfov", 0.6}, {"aspectRatio", 4.0 / 3.0}, {"znear", 0.05}}}}};
  w.add_node({{"name", "camera"}, {"camera", 0}, {"translation", {0, 1.2, 3.0}}, {"rotation", {-0.0998, 0, 0, 0.995}}});
  doc["extensionsUsed"] = {"KHR_lights_punctual"};
  // 6830 cd: 10 W/sr once divided by 683 lm/W (docs/layers.md, Units).
  doc["extensions"]["KHR_lights_punctual"]["lights"] = {
      {{"type", "point"}, {"intensity", 6830.0}, {"color", {1, 1, 1}}}};
  w.add_node(
      {{"name", "lamp"}, {"translation", {0.5, 2.5, 1.5}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  w.write_gltf(dir / "scene.gltf");

  // The same scene with its buffer and image embedded as data: URIs.
  json embedded = json::parse(read_text_file(dir / "scene.gltf"));
  embedded["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(read_bytes(dir / "scene.bin"));
  embedded["images"][0]["uri"] = "data:image/png;base64," + base64(read_bytes(dir / "stripes.png"));
  fs::create_directories(dir / "embedded");
  std::ofstream(dir / "embedded" / "scene.gltf") << embedded.dump();

  const std::string space = R"({"version": 1, "scene": "SCENE", "camera": "camera",
    "image": {"width": 64, "height": 48, "supersampling": 2}, "samples_per_pixel": 4, "block": [4, 2],
    "dimensions": [
      {"name": "pan", "kind": "camera_orbit", "samples": 4, "center": [0, 1.2, 3], "axis": [0, 1, 0], "start_deg": -30, "end_deg": 30},
      {"name": "light", "kind": "light_pendulum", "samples": 2, "light": "lamp", "pivot": [0, 3.2, 1.5], "axis": [0, 0, 1], "amplitude_deg": 20}]})";
  std::string text = space;
  text.replace(text.find("SCENE"), 5, "scene.gltf");
  std::ofstream(dir / "space.json") << text;
  text = space;
  text.replace(text.find("SCENE"), 5, "embedded/scene.gltf");
  std::ofstream(dir / "space-embedded.json") << text;
}

class RealScene : public test::VulkanTest {
 protected:
  // The compile runs once for the suite; a failure is reported by every test (SetUp), never as
  // a silently skipped suite.
  static void SetUpTestSuite() {
    dir_ = new test::ScratchDir;
    write_scene(dir_->path());
    const std::string space = (*dir_ / "space.json").string(), work = (*dir_ / "work").string();
    ok_ = test::run_command(compile() + " all " + space + " --work " + work + " --ratio 24 -o " +
                                (*dir_ / "content.rfpack").string(),
                            &all_output_) == 0;
  }
  static void TearDownTestSuite() { delete dir_; }
  void SetUp() override {
    VulkanTest::SetUp();
    ASSERT_TRUE(ok_) << "rayfold-compile all failed:\n" << all_output_;
  }

  static json report() { return json::parse(read_text_file(*dir_ / "work" / "report.json")); }

  static inline test::ScratchDir* dir_ = nullptr;
  static inline bool ok_ = false;
  static inline std::string all_output_;
};

TEST_F(RealScene, InferWarnsOncePerObjectWithItsSampleRanges) {
  // Samples are numbered pan fastest: the post is out of view at pans 2 and 3 of both lights.
  const json infer = report().at("infer");
  EXPECT_EQ(infer.at("unseen").at("post").get<std::string>(), "2-3,6-7") << infer.at("unseen").dump();
  EXPECT_FALSE(infer.at("unseen").contains("floor"));
  size_t lines = 0;
  for (size_t at = 0; (at = all_output_.find("object 'post' covers no pixel enough", at)) != std::string::npos; ++at)
    ++lines;
  EXPECT_EQ(lines, 1u) << all_output_;
  EXPECT_NE(all_output_.find("object 'post' covers no pixel enough at 4 of 8 samples (2-3,6-7)"), std::string::npos)
      << all_output_;
}

TEST_F(RealScene, UnseenSamplesCostNoTextureBytes) {
  const codec::Rfpack pack = codec::Rfpack::open(*dir_ / "content.rfpack");
  const codec::ContentInfo& info = pack.info();
  const uint32_t post = uint32_t(std::find(info.objects.begin(), info.objects.end(), "post") - info.objects.begin());
  ASSERT_LT(post, info.objects.size());
  size_t blocks = 0, images_on_unseen_only = 0, coded = 0;
  for (size_t i = 0; i < info.images.size(); ++i) coded += pack.image_bytes(i) > 0;
  for (size_t b = 0; b < info.blocks.size(); ++b) {
    const codec::ObjectBlock& block = info.blocks[b];
    if (block.object != post) continue;
    ++blocks;
    // One block of 4 pans × 2 lights, unseen at pans 2 and 3 (leaves 2, 3, 6, 7).
    EXPECT_EQ(block.unseen, (std::vector<uint32_t>{2, 3, 6, 7}));
    for (const codec::LayerPyramid& layer : block.layers)
      for (const codec::PyramidLevel& level : layer.levels) {
        const std::vector<uint32_t> grid = codec::level_grid(block.count, level.shift);
        const uint32_t cells = grid[0] * grid[1];
        for (uint32_t c = 0; c < cells; ++c) {
          // The leaves this cell adds to: are they all unseen?
          bool all_unseen = true;
          for (uint32_t leaf = 0; leaf < 8; ++leaf) {
            const std::vector<uint32_t> at = {leaf % 4, leaf / 4};
            if (codec::level_cell(block.count, level.shift, at) != c) continue;
            all_unseen &= std::binary_search(block.unseen.begin(), block.unseen.end(), leaf);
          }
          if (!all_unseen) continue;
          ++images_on_unseen_only;
          EXPECT_EQ(pack.image_bytes(level.first_image + c), 0u) << "image " << level.first_image + c;
        }
      }
  }
  EXPECT_EQ(blocks, 1u);
  // The leaves' level alone has four such images per layer; the adaptive schedule may add more.
  EXPECT_GE(images_on_unseen_only, 8u);
  EXPECT_GT(coded, 0u);
  std::string output;
  ASSERT_EQ(test::run_command(compile() + " inspect " + (*dir_ / "content.rfpack").string(), &output), 0) << output;
  EXPECT_NE(output.find("post is unseen (no texture coded) at 4 samples inside its blocks: 2-3,6-7"), std::string::npos)
      << output;
}

TEST_F(RealScene, PlayedFramesEqualTheReferenceRasterAtSeenAndUnseenSamples) {
  const PlaybackContent content = PlaybackContent::open(*dir_ / "content.rfpack");
  const codec::ContentInfo& info = content.pack.info();
  Player player(context(), content);
  codec::ContentRaster raster(context(), content.scene, content.space, info.filter);
  codec::TextureDecoder cpu(info, [&](size_t i) { return content.pack.image(i); });
  for (size_t s = 0; s < content.space.sample_count(); ++s) {
    const std::vector<int> index = content.space.multi_index(s);
    const std::vector<uint32_t> sample(index.begin(), index.end());
    const std::vector<std::optional<codec::ObjectTexture>> textures = codec::decode_textures(cpu, info, sample);
    const std::vector<uint8_t> expected = codec::display_bytes(raster.render(s, textures), info.gamma);
    player.render(ParameterPoint(index.begin(), index.end()));
    const std::vector<uint8_t> played = player.read_rgb8();
    ASSERT_EQ(played.size(), expected.size());
    int worst = 0;
    for (size_t i = 0; i < played.size(); ++i) worst = std::max(worst, std::abs(int(played[i]) - int(expected[i])));
    // Within 1/255: the device and the CPU round a value at a quantization boundary differently.
    EXPECT_LE(worst, 1) << "sample " << s;
  }
}

TEST_F(RealScene, GltfWithSideCarFilesAndWithEmbeddedDataBothPlay) {
  // The side-car scene went through `all` above; the embedded one is encoded from the same
  // inferred textures. Each pack holds the scene as a GLB and plays without the glTF's files.
  const std::string embedded_pack = (*dir_ / "embedded.rfpack").string();
  std::string output;
  ASSERT_EQ(test::run_command(compile() + " encode " + (*dir_ / "space-embedded.json").string() + " --work " +
                                  (*dir_ / "work").string() + " --ratio 24 --no-evaluate -o " + embedded_pack,
                              &output),
            0)
      << output;
  for (const std::string& pack : {(*dir_ / "content.rfpack").string(), embedded_pack}) {
    SCOPED_TRACE(pack);
    const fs::path moved = *dir_ / "elsewhere" / fs::path(pack).filename();
    fs::create_directories(moved.parent_path());
    fs::copy_file(pack, moved, fs::copy_options::overwrite_existing);
    const fs::path frames = *dir_ / ("frames-" + fs::path(pack).stem().string());
    ASSERT_EQ(test::run_command(test::program("rayfold-play").string() + " " + moved.string() +
                                    " --headless --trajectory diagonal --frames 4 --out " + frames.string(),
                                &output),
              0)
        << output;
    for (int f = 0; f < 4; ++f) EXPECT_TRUE(fs::exists(frames / fmt::format("frame-{:04}.png", f))) << f;
    // The stored scene is a GLB that carries the texture in its BIN chunk.
    const codec::Rfpack opened = codec::Rfpack::open(moved);
    const std::span<const uint8_t> glb = opened.scene_glb();
    const std::string bytes(reinterpret_cast<const char*>(glb.data()), glb.size());
    EXPECT_TRUE(bytes.starts_with("glTF"));
    EXPECT_NE(bytes.find("\"mimeType\":\"image/png\""), std::string::npos);
    EXPECT_EQ(bytes.find("stripes.png"), std::string::npos);
    EXPECT_NE(bytes.find("\x89PNG"), std::string::npos);
  }
}

}  // namespace
}  // namespace rayfold::player
