// scene_as_glb: a .gltf repacked as one GLB loads to the very scene the .gltf loads to (meshes,
// Draco meshes included, materials, the texture's pixels), from bytes alone; a .glb passes
// through unchanged; missing or malformed side-car data is a one-line bad-input error.

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include <nlohmann/json.hpp>

#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/image/png.h"
#include "engine/scene/glb_packing.h"
#include "engine/scene/scene.h"
#include "tests/support/expect_error.h"
#include "tests/support/gltf_writer.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// A plain torus, a Draco torus and a textured material with a side-car PNG.
test::GltfWriter textured_scene(const fs::path& dir) {
  test::GltfWriter w;
  Image checker(8, 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 8; ++x)
      checker.at(x, y) = (x + y) % 2 ? glm::vec4(1, 0.5f, 0.25f, 1) : glm::vec4(0, 0.2f, 0.6f, 1);
  write_png(dir / "checker.png", checker, PngEncoding::Linear);
  json& doc = w.doc();
  doc["images"] = {{{"uri", "checker.png"}}};
  doc["textures"] = {{{"source", 0}}};
  doc["materials"] = {{{"name", "painted"},
                       {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}, {"roughnessFactor", 0.4}}}}};
  const int plain = w.add_mesh(test::make_torus(12, 8, 0.5f, 0.2f), "plain");
  const int draco = w.add_draco_mesh(test::make_torus(10, 6, 0.4f, 0.1f), "draco");
  doc["meshes"][plain]["primitives"][0]["material"] = 0;
  w.add_node({{"name", "plain"}, {"mesh", plain}});
  w.add_node({{"name", "draco"}, {"mesh", draco}, {"translation", {1, 0, 0}}});
  doc["cameras"] = {{{"type", "perspective"}, {"perspective", {{"yfov", 0.7}, {"znear", 0.05}}}}};
  w.add_node({{"name", "camera"}, {"camera", 0}, {"translation", {0, 0, 3}}});
  return w;
}

// The call must fail as bad input with `text` in its message, naming the file.
template <typename F>
void expect_bad_input(F&& f, const std::string& text) {
  const Error e = test::expect_error(std::forward<F>(f));
  EXPECT_EQ(e.kind(), ErrorKind::BadInput) << e.what();
  EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("scene.gltf"), std::string::npos) << e.what();
}

void expect_same_scene(const Scene& a, const Scene& b) {
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (size_t o = 0; o < a.objects.size(); ++o) {
    SCOPED_TRACE(a.objects[o].name);
    EXPECT_EQ(a.objects[o].name, b.objects[o].name);
    EXPECT_EQ(a.objects[o].mesh.positions, b.objects[o].mesh.positions);
    EXPECT_EQ(a.objects[o].mesh.normals, b.objects[o].mesh.normals);
    EXPECT_EQ(a.objects[o].mesh.uvs, b.objects[o].mesh.uvs);
    EXPECT_EQ(a.objects[o].mesh.indices, b.objects[o].mesh.indices);
    EXPECT_EQ(a.objects[o].material, b.objects[o].material);
  }
  ASSERT_EQ(a.textures.size(), b.textures.size());
  for (size_t t = 0; t < a.textures.size(); ++t) {
    ASSERT_EQ(a.textures[t].image.pixel_count(), b.textures[t].image.pixel_count());
    for (size_t p = 0; p < a.textures[t].image.pixel_count(); ++p)
      EXPECT_EQ(a.textures[t].image.pixels()[p], b.textures[t].image.pixels()[p]) << "texel " << p;
  }
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (size_t m = 0; m < a.materials.size(); ++m) EXPECT_EQ(a.materials[m].roughness, b.materials[m].roughness);
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  for (size_t n = 0; n < a.nodes.size(); ++n) EXPECT_EQ(a.nodes[n].world, b.nodes[n].world);
}

TEST(GlbPacking, AGltfWithSideCarFilesPacksToTheSameScene) {
  test::ScratchDir dir;
  textured_scene(dir.path()).write_gltf(dir / "scene.gltf");
  const std::vector<std::byte> glb = scene_as_glb(dir / "scene.gltf");
  ASSERT_GE(glb.size(), 12u);
  EXPECT_EQ(std::memcmp(glb.data(), "glTF", 4), 0);
  // Loaded from memory with no directory to find side-car files in: everything is inside.
  const Scene packed = load_gltf_bytes(glb, (dir / "nowhere").string());
  expect_same_scene(load_gltf((dir / "scene.gltf").string()), packed);
  ASSERT_EQ(packed.textures.size(), 1u);
  EXPECT_EQ(packed.textures[0].image.width(), 8);
}

TEST(GlbPacking, AGlbIsKeptByteForByte) {
  test::ScratchDir dir;
  textured_scene(dir.path()).write_glb(dir / "scene.glb");
  const std::vector<std::byte> bytes = read_file(dir / "scene.glb");
  EXPECT_EQ(scene_as_glb(dir / "scene.glb"), bytes);
}

TEST(GlbPacking, MissingOrInconsistentSideCarDataIsBadInput) {
  test::ScratchDir dir;
  textured_scene(dir.path()).write_gltf(dir / "scene.gltf");
  fs::remove(dir / "checker.png");
  expect_bad_input([&] { scene_as_glb(dir / "scene.gltf"); }, "image 0's file 'checker.png' was not found");
  textured_scene(dir.path()).write_gltf(dir / "scene.gltf");
  std::ofstream(dir / "scene.bin", std::ios::trunc) << "short";
  expect_bad_input([&] { scene_as_glb(dir / "scene.gltf"); }, "buffer 0 holds 5 bytes, not its byteLength");
  textured_scene(dir.path()).write_gltf(dir / "scene.gltf");
  std::ofstream(dir / "checker.png", std::ios::trunc) << "not an image";
  expect_bad_input([&] { scene_as_glb(dir / "scene.gltf"); }, "image 0 is neither PNG nor JPEG");
}

}  // namespace
}  // namespace rayfold
