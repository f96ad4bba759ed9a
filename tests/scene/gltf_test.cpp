// load_gltf: plain vs Draco-compressed meshes, the Cycles sample scene, and bad input.

#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "engine/core/error.h"
#include "engine/scene/scene.h"
#include "tests/support/gltf_writer.h"
#include "tests/support/shared_sample.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {

using nlohmann::json;

void write_text(const std::filesystem::path& path, const std::string& text) { std::ofstream(path) << text; }

// Runs load_gltf expecting a one-line bad-input Error whose message contains `needle`.
void expect_bad_input(const std::filesystem::path& path, const std::string& needle, SceneLoadOptions options = {}) {
  try {
    load_gltf(path.string(), options);
    ADD_FAILURE() << "expected a bad-input error containing '" << needle << "'";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput) << e.what();
    const std::string what = e.what();
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_NE(what.find(path.string()), std::string::npos) << "names the file: " << what;
  }
}

float range_of(const std::vector<glm::vec3>& v) {
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (const glm::vec3& p : v) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  const glm::vec3 extent = hi - lo;
  return std::max(extent.x, std::max(extent.y, extent.z));
}

TEST(Gltf, DracoMatchesPlainWithinQuantization) {
  test::ScratchDir dir;
  const test::TestMesh torus = test::make_torus(24, 12, 1.0f, 0.35f);  // 576 triangles, 325 vertices
  const test::DracoBits bits;                                          // position 14, normal 10, texcoord 12

  test::GltfWriter plain;
  plain.add_node({{"name", "torus"}, {"mesh", plain.add_mesh(torus, "torus")}});
  plain.write_gltf(dir / "plain.gltf");
  test::GltfWriter draco;
  draco.add_node({{"name", "torus"}, {"mesh", draco.add_draco_mesh(torus, "torus", bits)}});
  draco.write_glb(dir / "draco.glb");

  const Scene a = load_gltf((dir / "plain.gltf").string());
  const Scene b = load_gltf((dir / "draco.glb").string());
  ASSERT_EQ(a.objects.size(), 1u);
  ASSERT_EQ(b.objects.size(), 1u);
  const Mesh& pm = a.objects[0].mesh;
  const Mesh& dm = b.objects[0].mesh;
  EXPECT_EQ(b.objects[0].name, "torus");
  ASSERT_EQ(pm.triangle_count(), 576u);
  ASSERT_EQ(dm.triangle_count(), pm.triangle_count());
  EXPECT_EQ(dm.positions.size(), pm.positions.size());
  ASSERT_EQ(dm.uvs.size(), dm.positions.size());
  ASSERT_EQ(dm.normals.size(), dm.positions.size());

  // Draco quantizes each attribute on a uniform grid over its largest extent, so a decoded value
  // is off by at most half a step; we allow one step, range / (2^bits − 1), for float rounding.
  const float position_bound = range_of(torus.positions) / float((1 << bits.position) - 1);
  const float uv_bound = 1.0f / float((1 << bits.texcoord) - 1);

  // Draco reorders vertices and triangles, so each decoded corner is matched to the nearest
  // plain vertex (positions and uvs together), and each triangle must then exist in the plain
  // mesh with the same orientation.
  auto nearest = [&](glm::vec3 p, glm::vec2 uv) {
    size_t best = 0;
    float best_d = INFINITY;
    for (size_t i = 0; i < pm.positions.size(); ++i) {
      const float d = glm::length(pm.positions[i] - p) + glm::length(pm.uvs[i] - uv);
      if (d < best_d) best_d = d, best = i;
    }
    return best;
  };
  auto canonical = [](uint32_t x, uint32_t y, uint32_t z) {  // rotation that starts at the smallest
    if (y < x && y < z) return std::array<uint32_t, 3>{y, z, x};
    if (z < x && z < y) return std::array<uint32_t, 3>{z, x, y};
    return std::array<uint32_t, 3>{x, y, z};
  };
  std::set<std::array<uint32_t, 3>> plain_triangles;
  for (size_t t = 0; t < pm.indices.size(); t += 3)
    plain_triangles.insert(canonical(pm.indices[t], pm.indices[t + 1], pm.indices[t + 2]));

  float worst_position = 0.0f, worst_uv = 0.0f, worst_normal_dot = 1.0f;
  size_t unmatched = 0;
  for (size_t t = 0; t < dm.indices.size(); t += 3) {
    uint32_t corner[3];
    for (size_t k = 0; k < 3; ++k) {
      const uint32_t v = dm.indices[t + k];
      const size_t m = nearest(dm.positions[v], dm.uvs[v]);
      corner[k] = static_cast<uint32_t>(m);
      worst_position = std::max(worst_position, glm::length(dm.positions[v] - pm.positions[m]));
      const glm::vec2 duv = glm::abs(dm.uvs[v] - pm.uvs[m]);
      worst_uv = std::max(worst_uv, std::max(duv.x, duv.y));
      worst_normal_dot = std::min(worst_normal_dot, glm::dot(dm.normals[v], pm.normals[m]));
    }
    if (!plain_triangles.count(canonical(corner[0], corner[1], corner[2]))) ++unmatched;
  }
  // The position bound is per component; a 3-vector's error is at most √3 times that.
  EXPECT_LE(worst_position, std::sqrt(3.0f) * position_bound);
  EXPECT_LE(worst_uv, uv_bound);
  EXPECT_GT(worst_normal_dot, 0.999f);  // 10-bit octahedral normals: well under 3°
  EXPECT_EQ(unmatched, 0u);
}

TEST(Gltf, InterleavedNormalizedAndSparseAccessors) {
  // A quad with interleaved vertices: float position (12 bytes) + normalized ushort uv (4 bytes),
  // 16-byte stride; unsigned-byte indices; a sparse substitution moving vertex 2.
  struct Vertex {
    float p[3];
    uint16_t uv[2];
  };
  const Vertex vertices[] = {{{0, 0, 0}, {0, 0}},
                             {{1, 0, 0}, {65535, 0}},
                             {{1, 1, 0}, {65535, 65535}},
                             {{0, 1, 0}, {0, 32768}}};
  const uint8_t indices[] = {0, 1, 2, 0, 2, 3};
  const uint8_t sparse_index[] = {2};
  const float sparse_value[] = {2.0f, 3.0f, 0.0f};
  test::GltfWriter w;
  const int view = w.add_view(vertices, sizeof vertices);
  w.doc()["bufferViews"][static_cast<size_t>(view)]["byteStride"] = sizeof(Vertex);
  const int position = w.add_accessor(view, 5126, 4, "VEC3");
  const int uv = w.add_accessor(view, 5123, 4, "VEC2");
  w.doc()["accessors"][static_cast<size_t>(uv)]["byteOffset"] = 12;
  w.doc()["accessors"][static_cast<size_t>(uv)]["normalized"] = true;
  w.doc()["accessors"][static_cast<size_t>(position)]["sparse"] = {
      {"count", 1},
      {"indices", {{"bufferView", w.add_view(sparse_index, sizeof sparse_index)}, {"componentType", 5121}}},
      {"values", {{"bufferView", w.add_view(sparse_value, sizeof sparse_value)}}}};
  const int index = w.add_accessor(w.add_view(indices, sizeof indices), 5121, 6, "SCALAR");
  w.doc()["meshes"] = json::array(
      {{{"primitives",
         json::array({{{"attributes", {{"POSITION", position}, {"TEXCOORD_0", uv}}}, {"indices", index}}})}}});
  w.add_node({{"name", "quad"}, {"mesh", 0}});
  test::ScratchDir dir;
  w.write_glb(dir / "quad.glb");

  const Scene scene = load_gltf((dir / "quad.glb").string());
  const Mesh& m = scene.objects[0].mesh;
  ASSERT_EQ(m.triangle_count(), 2u);
  // No normals in the file: flat, so each triangle got its own three corners, in index order.
  ASSERT_EQ(m.positions.size(), 6u);
  EXPECT_EQ(m.positions[1], glm::vec3(1, 0, 0));
  EXPECT_EQ(m.positions[2], glm::vec3(2, 3, 0));  // the sparse value
  EXPECT_EQ(m.uvs[2], glm::vec2(1, 1));
  EXPECT_NEAR(m.uvs[5].y, 32768.0f / 65535.0f, 1e-7f);
  EXPECT_EQ(m.normals[0], glm::vec3(0, 0, 1));
}

TEST(Gltf, MissingNormalsBecomeFlat) {
  test::ScratchDir dir;
  const test::TestMesh torus = test::make_torus(8, 6, 1.0f, 0.3f);
  test::GltfWriter w;
  w.add_node({{"name", "ring"}, {"mesh", w.add_mesh(torus, "ring", true, false)}});
  w.write_glb(dir / "flat.glb");
  const Scene scene = load_gltf((dir / "flat.glb").string());
  const Mesh& m = scene.objects[0].mesh;
  ASSERT_EQ(m.positions.size(), m.indices.size());  // every triangle owns its corners
  for (size_t t = 0; t < m.indices.size(); t += 3) {
    const glm::vec3 p0 = m.positions[t], p1 = m.positions[t + 1], p2 = m.positions[t + 2];
    for (size_t k = 0; k < 3; ++k) {
      EXPECT_NEAR(glm::length(m.normals[t + k]), 1.0f, 1e-5f);
      EXPECT_NEAR(glm::dot(m.normals[t + k], p1 - p0), 0.0f, 1e-5f);
      EXPECT_NEAR(glm::dot(m.normals[t + k], p2 - p0), 0.0f, 1e-5f);
    }
  }
}

TEST(Gltf, CamerasLightsAnimationsAndNames) {
  test::ScratchDir dir;
  test::GltfWriter w;
  const int mesh = w.add_mesh(test::make_torus(6, 4, 1.0f, 0.25f), "m");
  w.add_node({{"mesh", mesh}});  // unnamed → node0
  w.add_node({{"name", "twin"}, {"mesh", mesh}});
  w.add_node({{"name", "twin"}, {"mesh", mesh}, {"translation", {0, 2, 0}}});  // duplicate → twin.1
  w.add_node({{"name", "cam"}, {"camera", 0}, {"translation", {0, 0, 4}}});
  w.add_node({{"name", "lamp"},
              {"translation", {1, 3, 0}},
              {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}},
              {"extras", {{"rayfold", {{"sphere_light_radius", 0.25}}}}}});
  w.doc()["cameras"] = json::array({{{"type", "perspective"}, {"perspective", {{"yfov", 0.6}, {"znear", 0.1}}}}});
  w.doc()["extensions"]["KHR_lights_punctual"]["lights"] = json::array(
      {{{"type", "spot"}, {"intensity", 40.0}, {"color", {1.0, 0.5, 0.25}}, {"spot", {{"outerConeAngle", 0.5}}}}});
  w.doc()["materials"] = json::array({{{"name", "glow"},
                                       {"emissiveFactor", {0.5, 1.0, 0.0}},
                                       {"extensions",
                                        {{"KHR_materials_emissive_strength", {{"emissiveStrength", 4.0}}},
                                         {"KHR_materials_transmission", {{"transmissionFactor", 0.75}}},
                                         {"KHR_materials_ior", {{"ior", 1.33}}}}}}});
  w.doc()["meshes"][0]["primitives"][0]["material"] = 0;
  // A LINEAR translation of node "twin" from y=0 to y=4 over one second, and a weights
  // channel that must be ignored with a warning.
  const float times[] = {0.0f, 1.0f};
  const float moves[] = {0, 0, 0, 0, 4, 0};
  const int t = w.add_accessor(w.add_view(times, sizeof times), 5126, 2, "SCALAR");
  w.doc()["accessors"][static_cast<size_t>(t)]["min"] = {0.0};
  w.doc()["accessors"][static_cast<size_t>(t)]["max"] = {1.0};
  const int v = w.add_accessor(w.add_view(moves, sizeof moves), 5126, 2, "VEC3");
  w.doc()["animations"] =
      json::array({{{"name", "rise"},
                    {"samplers", json::array({{{"input", t}, {"output", v}, {"interpolation", "LINEAR"}}})},
                    {"channels", json::array({{{"sampler", 0}, {"target", {{"node", 1}, {"path", "translation"}}}},
                                              {{"sampler", 0}, {"target", {{"node", 1}, {"path", "weights"}}}}})}}});
  w.write_gltf(dir / "scene.gltf");

  Scene scene = load_gltf((dir / "scene.gltf").string());
  ASSERT_EQ(scene.objects.size(), 3u);
  EXPECT_EQ(scene.objects[0].name, "node0");
  EXPECT_EQ(scene.objects[1].name, "twin");
  EXPECT_EQ(scene.objects[2].name, "twin.1");
  EXPECT_EQ(scene.find_node("twin.1"), 2);
  const Material& glow = scene.material_of(scene.objects[0]);
  EXPECT_FLOAT_EQ(glow.emissive.x, 2.0f);
  EXPECT_FLOAT_EQ(glow.emissive.y, 4.0f);
  EXPECT_FLOAT_EQ(glow.transmission, 0.75f);
  EXPECT_FLOAT_EQ(glow.ior, 1.33f);
  ASSERT_EQ(scene.cameras.size(), 1u);
  EXPECT_EQ(scene.cameras[0].name, "cam");
  EXPECT_FLOAT_EQ(scene.cameras[0].yfov, 0.6f);
  EXPECT_EQ(scene.cameras[0].zfar, 0.0f);  // absent: infinite
  ASSERT_EQ(scene.lights.size(), 1u);
  EXPECT_EQ(scene.lights[0].name, "lamp");
  EXPECT_EQ(scene.lights[0].type, LightType::Spot);
  EXPECT_FLOAT_EQ(scene.lights[0].sphere_radius, 0.25f);
  EXPECT_FLOAT_EQ(scene.lights[0].outer_cone, 0.5f);
  EXPECT_EQ(scene.light_position(scene.lights[0]), glm::vec3(1, 3, 0));
  EXPECT_EQ(scene.light_direction(scene.lights[0]), glm::vec3(0, 0, -1));
  ASSERT_EQ(scene.animations.size(), 1u);
  EXPECT_EQ(scene.animations[0].channels.size(), 1u);  // the weights channel is dropped
  scene.apply_animation("rise", 0.25f);
  EXPECT_EQ(glm::vec3(scene.nodes[1].world[3]), glm::vec3(0, 1, 0));
}

TEST(Gltf, CyclesCornellSample) {
  const std::filesystem::path path = test::shared_dir() / "samples/cycles-cornell/cornell.gltf";
  RAYFOLD_NEED_SHARED_SAMPLE(path);
  Scene scene = load_gltf(path.string());
  const std::vector<std::string> names = {"floor",   "backwall", "leftwall", "rightwall",
                                          "ceiling", "ball",     "cube",     "lamp"};
  ASSERT_EQ(scene.objects.size(), names.size());
  for (size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(scene.objects[i].name, names[i]);
    EXPECT_EQ(scene.objects[i].mesh.uvs.size(), scene.objects[i].mesh.positions.size());
  }
  EXPECT_EQ(scene.triangle_count(), 3084u);
  ASSERT_EQ(scene.lights.size(), 1u);
  EXPECT_EQ(scene.lights[0].name, "keylight");
  EXPECT_EQ(scene.lights[0].type, LightType::Point);
  EXPECT_FLOAT_EQ(scene.lights[0].sphere_radius, 0.1f);
  EXPECT_FLOAT_EQ(scene.lights[0].intensity, 10.0f / 683.0f);  // 10 cd in W/sr (docs/layers.md, Units)
  ASSERT_EQ(scene.cameras.size(), 1u);
  EXPECT_EQ(scene.cameras[0].name, "camera");
  EXPECT_FLOAT_EQ(scene.cameras[0].yfov, 0.75f);
  EXPECT_NEAR(scene.cameras[0].aspect_ratio, 4.0f / 3.0f, 1e-6f);
  EXPECT_FLOAT_EQ(scene.cameras[0].zfar, 50.0f);
  EXPECT_NO_THROW(scene.animation("orbit"));
  EXPECT_NO_THROW(scene.animation("lift"));
  const Material& lamp = scene.material_of(*scene.find_object("lamp"));
  EXPECT_FLOAT_EQ(lamp.emissive.x, 12.0f);  // emissiveFactor 1 × emissiveStrength 12
  const Material& floor = scene.material_of(*scene.find_object("floor"));
  ASSERT_GE(floor.base_color_texture, 0);
  const Texture& tex = scene.textures[static_cast<size_t>(floor.base_color_texture)];
  EXPECT_GT(tex.image.width(), 0);
  EXPECT_TRUE(tex.srgb);
  EXPECT_EQ(scene.textures.size(), 4u);
  // The ball rises 0.6 m over "lift".
  const glm::vec3 before(scene.nodes[static_cast<size_t>(scene.find_node("ball"))].world[3]);
  scene.apply_animation("lift", scene.animation("lift").end_time);
  const glm::vec3 after(scene.nodes[static_cast<size_t>(scene.find_node("ball"))].world[3]);
  EXPECT_NEAR(after.y - before.y, 0.6f, 1e-5f);
}

TEST(Gltf, MalformedJsonIsBadInput) {
  test::ScratchDir dir;
  write_text(dir / "broken.gltf", "{ \"asset\": {\"version\": \"2.0\"}, \"nodes\": [ {\"name\": \n");
  expect_bad_input(dir / "broken.gltf", "not valid glTF JSON");
}

TEST(Gltf, MissingFileIsBadInput) {
  test::ScratchDir dir;
  expect_bad_input(dir / "absent.glb", "cannot open");
}

TEST(Gltf, MeshWithoutTexcoordsIsRefused) {
  test::ScratchDir dir;
  test::GltfWriter w;
  w.add_node({{"name", "vase"}, {"mesh", w.add_mesh(test::make_torus(6, 4, 1.0f, 0.25f), "vase", false)}});
  w.write_glb(dir / "nouv.glb");
  expect_bad_input(dir / "nouv.glb", "mesh has no TEXCOORD_0");
  expect_bad_input(dir / "nouv.glb", "object 'vase'");
  SceneLoadOptions lenient;
  lenient.require_texcoords = false;
  const Scene scene = load_gltf((dir / "nouv.glb").string(), lenient);
  EXPECT_TRUE(scene.objects[0].mesh.uvs.empty());
}

TEST(Gltf, UnsupportedContentIsBadInput) {
  test::ScratchDir dir;
  const test::TestMesh torus = test::make_torus(6, 4, 1.0f, 0.25f);
  auto variant = [&](const std::string& name, auto&& edit) {
    test::GltfWriter w;
    w.add_node({{"name", "thing"}, {"mesh", w.add_mesh(torus, "thing")}});
    edit(w);
    w.write_glb(dir / name);
    return dir / name;
  };
  expect_bad_input(variant("lines.glb", [](test::GltfWriter& w) { w.doc()["meshes"][0]["primitives"][0]["mode"] = 1; }),
                   "primitive mode 1 (LINES)");
  expect_bad_input(variant("ortho.glb",
                           [](test::GltfWriter& w) {
                             w.doc()["cameras"] = json::array(
                                 {{{"type", "orthographic"},
                                   {"orthographic", {{"xmag", 1}, {"ymag", 1}, {"znear", 0.1}, {"zfar", 10}}}}});
                             w.add_node({{"name", "cam"}, {"camera", 0}});
                           }),
                   "camera type 'orthographic'");
  expect_bad_input(variant("index.glb",
                           [](test::GltfWriter& w) {
                             const uint32_t bad[] = {0, 1, 9999};
                             w.doc()["meshes"][0]["primitives"][0]["indices"] =
                                 w.add_accessor(w.add_view(bad, sizeof bad), 5125, 3, "SCALAR");
                           }),
                   "index 9999 is out of range");
  expect_bad_input(variant("required.glb",
                           [](test::GltfWriter& w) { w.doc()["extensionsRequired"] = {"KHR_texture_basisu"}; }),
                   "requires glTF extension 'KHR_texture_basisu'");
  expect_bad_input(variant("overrun.glb", [](test::GltfWriter& w) { w.doc()["accessors"][0]["count"] = 100000; }),
                   "reads past the end");
}

TEST(Gltf, BrokenDracoIsBadInputNotACrash) {
  test::ScratchDir dir;
  const test::TestMesh torus = test::make_torus(6, 4, 1.0f, 0.25f);
  {
    test::GltfWriter w;
    w.add_node({{"name", "knot"}, {"mesh", w.add_draco_mesh(torus, "knot")}});
    w.doc()["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]["bufferView"] = 42;
    w.write_glb(dir / "view.glb");
  }
  expect_bad_input(dir / "view.glb", "KHR_draco_mesh_compression: 'bufferView' is missing or out of range");
  {
    test::GltfWriter w;
    const int mesh = w.add_draco_mesh(torus, "knot");
    w.add_node({{"name", "knot"}, {"mesh", mesh}});
    // Point the extension at a view of garbage bytes instead of the Draco stream.
    const std::vector<uint8_t> garbage(64, 0x5a);
    w.doc()["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]["bufferView"] =
        w.add_view(garbage.data(), garbage.size());
    w.write_glb(dir / "garbage.glb");
  }
  expect_bad_input(dir / "garbage.glb", "Draco data could not be decoded");
}

}  // namespace
}  // namespace rayfold
