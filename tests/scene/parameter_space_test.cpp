// ParameterSpace: parsing space.json, sample and block indexing, posing a scene per sample.

#include <cmath>
#include <fstream>
#include <set>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "engine/core/error.h"
#include "engine/scene/parameter_space.h"
#include "tests/support/expect_error.h"
#include "tests/support/gltf_writer.h"
#include "tests/support/shared_sample.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace {

using nlohmann::json;

// The example of docs/space-format.md, with smaller counts.
json demo_space() {
  return json::parse(R"({
    "version": 1,
    "scene": "demo.glb",
    "camera": "camera",
    "image": {"width": 64, "height": 48, "supersampling": 2},
    "samples_per_pixel": 16,
    "block": [2, 8, 2, 4],
    "dimensions": [
      {"name": "view",  "kind": "camera_orbit", "samples": 3, "center": [0, 0, 0], "axis": [0, 1, 0], "start_deg": -90, "end_deg": 90},
      {"name": "light", "kind": "light_pendulum", "samples": 3, "light": "swing", "pivot": [0, 3, 0], "axis": [0, 0, 1], "amplitude_deg": 30},
      {"name": "t",     "kind": "animation", "samples": 5, "animation": "lift"},
      {"name": "spin",  "kind": "node_rotation", "samples": 4, "node": "vase", "axis": [0, 1, 0], "start_deg": 0, "end_deg": 360}
    ]
  })");
}

// A scene for demo_space(): camera at (0,0,5) looking at the origin, a vase at (1,0,0) that
// "lift" raises to (1,4,0) over 4 s, and a light "swing" hanging 2 m below the pivot.
Scene demo_scene() {
  Scene s;
  s.nodes.resize(3);
  s.nodes[0].name = "camera";
  s.nodes[0].translation = glm::vec3(0, 0, 5);
  s.nodes[1].name = "vase";
  s.nodes[1].translation = glm::vec3(1, 0, 0);
  s.nodes[2].name = "swing";
  s.nodes[2].translation = glm::vec3(0, 1, 0);
  Camera c;
  c.name = "camera";
  c.node = 0;
  s.cameras.push_back(c);
  Light l;
  l.name = "swing";
  l.node = 2;
  s.lights.push_back(l);
  Animation a;
  a.name = "lift";
  a.start_time = 0.0f;
  a.end_time = 4.0f;
  AnimationChannel ch;
  ch.node = 1;
  ch.times = {0.0f, 4.0f};
  ch.values = {glm::vec4(1, 0, 0, 0), glm::vec4(1, 4, 0, 0)};
  a.channels.push_back(ch);
  s.animations.push_back(a);
  s.update_world_transforms();
  return s;
}

ParameterSpace parse(const json& doc) { return ParameterSpace::parse(doc.dump(), "/spaces", "/spaces/space.json"); }

glm::vec3 position(const Scene& s, int node) { return glm::vec3(s.nodes[static_cast<size_t>(node)].world[3]); }

void expect_near(glm::vec3 a, glm::vec3 b, float tolerance = 1e-5f) {
  EXPECT_NEAR(glm::length(a - b), 0.0f, tolerance)
      << "(" << a.x << ", " << a.y << ", " << a.z << ") vs (" << b.x << ", " << b.y << ", " << b.z << ")";
}

TEST(ParameterSpace, ParsesTheDemo) {
  const ParameterSpace space = parse(demo_space());
  EXPECT_EQ(space.scene_path(), std::filesystem::path("/spaces/demo.glb"));
  EXPECT_EQ(space.camera_name(), "camera");
  EXPECT_EQ(space.image().width, 64);
  EXPECT_EQ(space.image().height, 48);
  EXPECT_EQ(space.image().supersampling, 2);
  EXPECT_EQ(space.samples_per_pixel(), 16);
  ASSERT_EQ(space.dimensions().size(), 4u);
  EXPECT_EQ(space.dimensions()[0].kind, DimensionKind::CameraOrbit);
  EXPECT_EQ(space.dimensions()[1].kind, DimensionKind::LightPendulum);
  EXPECT_EQ(space.dimensions()[2].kind, DimensionKind::Animation);
  EXPECT_EQ(space.dimensions()[3].kind, DimensionKind::NodeRotation);
  EXPECT_EQ(space.sample_count(), 3u * 3u * 5u * 4u);
}

TEST(ParameterSpace, DefaultsApply) {
  const json doc = json::parse(R"({"version": 1, "scene": "s.gltf", "image": {"width": 8, "height": 4},
    "dimensions": [{"name": "t", "kind": "animation", "samples": 20, "animation": "a"},
                   {"name": "u", "kind": "animation", "samples": 3, "animation": "b"}]})");
  const ParameterSpace space = parse(doc);
  EXPECT_EQ(space.camera_name(), "");
  EXPECT_EQ(space.image().supersampling, 1);
  EXPECT_EQ(space.samples_per_pixel(), 64);
  EXPECT_EQ(space.block_size(), (std::vector<int>{8, 3}));  // default 8, clamped to 3 samples
  EXPECT_EQ(space.block_grid(), (std::vector<int>{3, 1}));
  EXPECT_EQ(space.block_count(), 3u);
  // Blender Cycles' defaults: no direct clamp, indirect clamped at 10, no adaptive sampling.
  EXPECT_EQ(space.render_quality().clamp_direct, 0.0);
  EXPECT_EQ(space.render_quality().clamp_indirect, 10.0);
  EXPECT_EQ(space.render_quality().noise_threshold, 0.0);
}

TEST(ParameterSpace, ReadsClampsAndTheNoiseTarget) {
  json d = demo_space();
  d["clamp_direct"] = 50;
  d["clamp_indirect"] = 0;
  d["noise_threshold"] = 0.01;
  d["min_samples"] = 4;
  const ParameterSpace space = parse(d);
  EXPECT_EQ(space.render_quality().clamp_direct, 50.0);
  EXPECT_EQ(space.render_quality().clamp_indirect, 0.0);
  EXPECT_EQ(space.render_quality().noise_threshold, 0.01);
  EXPECT_EQ(space.render_quality().min_samples, 4);
  // Without min_samples, the default 16 is capped at the space's samples per pixel (16 here).
  d.erase("min_samples");
  d["samples_per_pixel"] = 9;
  EXPECT_EQ(parse(d).render_quality().min_samples, 9);
}

TEST(ParameterSpace, MultiIndexRoundTripsFirstDimensionFastest) {
  const ParameterSpace space = parse(demo_space());
  EXPECT_EQ(space.multi_index(0), (std::vector<int>{0, 0, 0, 0}));
  EXPECT_EQ(space.multi_index(1), (std::vector<int>{1, 0, 0, 0}));
  EXPECT_EQ(space.multi_index(3), (std::vector<int>{0, 1, 0, 0}));
  EXPECT_EQ(space.multi_index(9), (std::vector<int>{0, 0, 1, 0}));
  EXPECT_EQ(space.multi_index(179), (std::vector<int>{2, 2, 4, 3}));
  for (size_t i = 0; i < space.sample_count(); ++i) EXPECT_EQ(space.linear_index(space.multi_index(i)), i);
  EXPECT_THROW(space.multi_index(180), Error);
}

TEST(ParameterSpace, BlocksTileTheSamples) {
  const ParameterSpace space = parse(demo_space());
  EXPECT_EQ(space.block_size(), (std::vector<int>{2, 3, 2, 4}));  // 8 clamped to 3
  EXPECT_EQ(space.block_grid(), (std::vector<int>{2, 1, 3, 1}));
  ASSERT_EQ(space.block_count(), 6u);
  std::set<size_t> seen;
  for (size_t b = 0; b < space.block_count(); ++b) {
    const std::vector<size_t> samples = space.block_samples(b);
    EXPECT_TRUE(std::is_sorted(samples.begin(), samples.end()));
    for (size_t s : samples) {
      EXPECT_TRUE(seen.insert(s).second) << "sample " << s << " is in two blocks";
      EXPECT_EQ(space.block_of(s), b);
    }
  }
  EXPECT_EQ(seen.size(), space.sample_count());
  // The last block along "view" and "t" is the leftover one sample wide.
  const ParameterSpace::BlockRange last = space.block_range(5);
  EXPECT_EQ(last.first, (std::vector<int>{2, 0, 4, 0}));
  EXPECT_EQ(last.count, (std::vector<int>{1, 3, 1, 4}));
  EXPECT_EQ(space.block_samples(5).size(), 12u);
}

TEST(ParameterSpace, StaggeredBlocksStartHalfABlockLater) {
  const ParameterSpace space = parse(demo_space());  // samples 3, 3, 5, 4; blocks 2, 3, 2, 4
  EXPECT_EQ(space.block_origin(0), (std::vector<int>{0, 0, 0, 0}));
  // Only dimensions with more than one block are staggered.
  EXPECT_EQ(space.block_origin(1), (std::vector<int>{1, 0, 1, 0}));
  EXPECT_EQ(space.block_grid(1), (std::vector<int>{2, 1, 3, 1}));
  std::set<size_t> seen;
  for (size_t b = 0; b < space.block_count(1); ++b)
    for (size_t s : space.block_samples(b, 1)) {
      EXPECT_TRUE(seen.insert(s).second) << "sample " << s << " is in two staggered blocks";
      EXPECT_EQ(space.block_of(s, 1), b);
    }
  EXPECT_EQ(seen.size(), space.sample_count());
  // Block 0 is the partial block before the staggered origin; block 1 along "t" spans [1, 3).
  EXPECT_EQ(space.block_range(0, 1).count, (std::vector<int>{1, 3, 1, 4}));
  const ParameterSpace::BlockRange middle = space.block_range(1 + 2 * 1, 1);  // view block 1, t block 1
  EXPECT_EQ(middle.first, (std::vector<int>{1, 0, 1, 0}));
  EXPECT_EQ(middle.count, (std::vector<int>{2, 3, 2, 4}));
  // No aligned boundary along a staggered dimension is a staggered one.
  for (int i = 1; i < 5; ++i) {
    std::vector<int> a{0, 0, i - 1, 0}, b{0, 0, i, 0};
    const bool aligned_cross = space.block_of(space.linear_index(a)) != space.block_of(space.linear_index(b));
    const bool staggered_cross = space.block_of(space.linear_index(a), 1) != space.block_of(space.linear_index(b), 1);
    EXPECT_FALSE(aligned_cross && staggered_cross) << "both grids change block between t = " << i - 1 << " and " << i;
  }
  EXPECT_THROW(space.block_origin(ParameterSpace::kBlockStaggers), Error);
}

TEST(ParameterSpace, StaggeringCanBeTurnedOff) {
  json doc = demo_space();
  EXPECT_EQ(parse(doc).block_grids(), 2);
  EXPECT_EQ(parse(doc).stagger_of_object(3), 1);
  doc["stagger"] = false;
  const ParameterSpace aligned = parse(doc);
  EXPECT_EQ(aligned.block_grids(), 1);
  for (size_t o = 0; o < 4; ++o) EXPECT_EQ(aligned.stagger_of_object(o), 0);
  doc["stagger"] = 1;
  EXPECT_NE(std::string(test::expect_error([&] { parse(doc); }).what()).find("'stagger' must be true or false"),
            std::string::npos);
}

TEST(ParameterSpace, ValuesAndWrapping) {
  ParameterSpace space = parse(demo_space());
  space.bind(demo_scene());
  const auto& d = space.dimensions();
  EXPECT_FALSE(d[0].wraps());
  EXPECT_DOUBLE_EQ(d[0].value(0), -90.0);
  EXPECT_DOUBLE_EQ(d[0].value(1), 0.0);
  EXPECT_DOUBLE_EQ(d[0].value(2), 90.0);
  EXPECT_DOUBLE_EQ(d[1].value(0), -30.0);                          // the pendulum swings from −amplitude …
  EXPECT_DOUBLE_EQ(d[1].value(2), 30.0);                           // … to +amplitude, inclusive
  for (int i = 0; i < 5; ++i) EXPECT_DOUBLE_EQ(d[2].value(i), i);  // 5 times over [0, 4] s
  EXPECT_TRUE(d[3].wraps());
  EXPECT_DOUBLE_EQ(d[3].value(1), 90.0);
  EXPECT_DOUBLE_EQ(d[3].value(3), 270.0);  // 360 itself is sample 0 again
  EXPECT_EQ(space.parameter_values(space.linear_index(std::vector<int>{2, 0, 3, 1})),
            (std::vector<double>{90.0, -30.0, 3.0, 90.0}));
}

TEST(ParameterSpace, CameraOrbitRotatesTheWholePlacement) {
  ParameterSpace space = parse(demo_space());
  Scene scene = demo_scene();
  space.bind(scene);
  EXPECT_EQ(space.camera_index(), 0);
  // view = −90°, 0°, +90° about +Y through the origin: (0,0,5) → (−5,0,0), (0,0,5), (5,0,0).
  const glm::vec3 expected[] = {{-5, 0, 0}, {0, 0, 5}, {5, 0, 0}};
  for (int i = 0; i < 3; ++i) {
    space.apply(scene, space.linear_index(std::vector<int>{i, 1, 0, 0}));
    expect_near(position(scene, 0), expected[i]);
    // Still looking at the centre: the view matrix puts the origin 5 m straight ahead.
    const glm::vec3 centre(scene.view_matrix(scene.cameras[0]) * glm::vec4(0, 0, 0, 1));
    expect_near(centre, glm::vec3(0, 0, -5));
  }
}

TEST(ParameterSpace, PendulumAndRotationAndAnimationCompose) {
  ParameterSpace space = parse(demo_space());
  Scene scene = demo_scene();
  space.bind(scene);
  // light −30° about +Z around (0,3,0): the rod (0,−2,0) turns to (−1, −√3, 0).
  space.apply(scene, space.linear_index(std::vector<int>{1, 0, 2, 1}));
  expect_near(position(scene, 2), glm::vec3(-1.0f, 3.0f - std::sqrt(3.0f), 0.0f));
  EXPECT_NEAR(glm::length(position(scene, 2) - glm::vec3(0, 3, 0)), 2.0f, 1e-5f);
  // t = 2 s lifts the vase to (1,2,0); spin = 90° about its own origin keeps it there and
  // turns its local +X to world −Z.
  expect_near(position(scene, 1), glm::vec3(1, 2, 0));
  expect_near(glm::vec3(scene.nodes[1].world[0]), glm::vec3(0, 0, -1));
  // Applying another sample starts from the as-loaded pose, not from this one.
  space.apply(scene, 0);
  expect_near(position(scene, 2), glm::vec3(-1.0f, 3.0f - std::sqrt(3.0f), 0.0f));
  expect_near(position(scene, 1), glm::vec3(1, 0, 0));
  expect_near(glm::vec3(scene.nodes[1].world[0]), glm::vec3(1, 0, 0));
  space.apply(scene, space.linear_index(std::vector<int>{1, 1, 0, 0}));
  expect_near(position(scene, 2), glm::vec3(0, 1, 0));
}

TEST(ParameterSpace, LoadResolvesTheScenePathAndLoadsTheScene) {
  test::ScratchDir dir;
  std::filesystem::create_directories(dir / "scenes");
  test::GltfWriter w;
  w.add_node(
      {{"name", "vase"}, {"mesh", w.add_mesh(test::make_torus(8, 6, 0.5f, 0.2f), "vase")}, {"translation", {1, 0, 0}}});
  w.add_node({{"name", "camera"}, {"camera", 0}, {"translation", {0, 0, 5}}});
  w.add_node(
      {{"name", "swing"}, {"translation", {0, 1, 0}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  w.doc()["cameras"] = json::array({{{"type", "perspective"}, {"perspective", {{"yfov", 0.8}, {"znear", 0.05}}}}});
  w.doc()["extensions"]["KHR_lights_punctual"]["lights"] = json::array({{{"type", "point"}, {"name", "bulb"}}});
  const float times[] = {0.0f, 4.0f};
  const float moves[] = {1, 0, 0, 1, 4, 0};
  const int t = w.add_accessor(w.add_view(times, sizeof times), 5126, 2, "SCALAR");
  const int v = w.add_accessor(w.add_view(moves, sizeof moves), 5126, 2, "VEC3");
  w.doc()["animations"] = json::array(
      {{{"name", "lift"},
        {"samplers", json::array({{{"input", t}, {"output", v}}})},
        {"channels", json::array({{{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}}})}}});
  w.write_glb(dir / "scenes/demo.glb");
  json doc = demo_space();
  doc["scene"] = "scenes/demo.glb";
  std::ofstream(dir / "space.json") << "// comments are allowed\n" << doc.dump(2);

  ParameterSpace space = ParameterSpace::load(dir / "space.json");
  EXPECT_EQ(space.scene_path(), (dir / "scenes/demo.glb").lexically_normal());
  Scene scene = space.load_scene();
  space.apply(scene, space.linear_index(std::vector<int>{2, 2, 1, 2}));
  expect_near(position(scene, 1), glm::vec3(5, 0, 0));                             // camera at +90°
  expect_near(position(scene, 2), glm::vec3(1.0f, 3.0f - std::sqrt(3.0f), 0.0f));  // light at +30°
  expect_near(position(scene, 0), glm::vec3(1, 1, 0));                             // t = 1 s
  expect_near(glm::vec3(scene.nodes[0].world[0]), glm::vec3(-1, 0, 0));            // spin 180°
}

TEST(ParameterSpace, CornellOrbitTimesLift) {
  const std::filesystem::path gltf = test::shared_dir() / "samples/cycles-cornell/cornell.gltf";
  RAYFOLD_NEED_SHARED_SAMPLE(gltf);
  // The sample's own space (its README): orbit × lift, 4 × 2, first dimension fastest.
  const json doc = {{"version", 1},
                    {"scene", gltf.string()},
                    {"image", {{"width", 160}, {"height", 120}}},
                    {"dimensions",
                     json::array({{{"name", "orbit"}, {"kind", "animation"}, {"samples", 4}, {"animation", "orbit"}},
                                  {{"name", "lift"}, {"kind", "animation"}, {"samples", 2}, {"animation", "lift"}}})}};
  ParameterSpace space = ParameterSpace::parse(doc.dump(), "/", "cornell-space.json");
  Scene scene = space.load_scene();
  Scene reference = load_gltf(gltf.string());
  const Animation& orbit = reference.animation("orbit");
  const Animation& lift = reference.animation("lift");
  space.apply(scene, 6);  // orbit 2, lift 1
  const float orbit_t = orbit.start_time + (orbit.end_time - orbit.start_time) * 2.0f / 3.0f;
  reference.apply_animation("orbit", orbit_t);
  reference.apply_animation("lift", lift.end_time);
  for (size_t i = 0; i < scene.nodes.size(); ++i)
    for (int c = 0; c < 4; ++c) expect_near(glm::vec3(scene.nodes[i].world[c]), glm::vec3(reference.nodes[i].world[c]));
}

// Expects `doc` to be refused with a one-line bad-input Error containing `needle`, when parsed
// or (bind = true) when bound to demo_scene().
void expect_bad_space(const json& doc, const std::string& needle, bool bind = false) {
  try {
    ParameterSpace space = parse(doc);
    if (bind) space.bind(demo_scene());
    ADD_FAILURE() << "expected a bad-input error containing '" << needle << "'";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput) << e.what();
    const std::string what = e.what();
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    EXPECT_NE(what.find("file '/spaces/space.json'"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

TEST(ParameterSpace, BadInput) {
  json d = demo_space();
  d["dimensions"][0]["kind"] = "orbitt";
  expect_bad_space(
      d, "dimension 'view': unknown kind 'orbitt' (expected animation, camera_orbit, light_pendulum, node_rotation)");
  d = demo_space();
  d["dimensions"][1]["samples"] = -2;
  expect_bad_space(d, "dimension 'light': field 'samples' must be an integer >= 1, not -2");
  d = demo_space();
  d["dimensions"][1]["samples"] = 0;
  expect_bad_space(d, "field 'samples' must be an integer >= 1, not 0");
  d = demo_space();
  d["dimensions"][1]["samples"] = 2.5;
  expect_bad_space(d, "field 'samples' must be an integer");
  d = demo_space();
  d["blocks"] = {8, 8};
  expect_bad_space(d,
                   "unknown field 'blocks' (expected version, scene, camera, image, samples_per_pixel, clamp_direct, "
                   "clamp_indirect, noise_threshold, min_samples, block, stagger, dimensions, envmap)");
  d = demo_space();
  d["clamp_indirect"] = -1;
  expect_bad_space(d, "field 'clamp_indirect' must not be negative (0 turns it off), not -1");
  d = demo_space();
  d["noise_threshold"] = -0.01;
  expect_bad_space(d, "field 'noise_threshold' must not be negative (0 turns it off), not -0.01");
  d = demo_space();
  d["samples_per_pixel"] = 64;
  d["noise_threshold"] = 0.01;
  d["min_samples"] = 128;
  expect_bad_space(d, "field 'min_samples' must be an integer from 1 to 64, not 128");
  d = demo_space();
  d["min_samples"] = 8;
  expect_bad_space(d, "field 'min_samples' needs a 'noise_threshold' above 0");
  d = demo_space();
  d["dimensions"][0]["centre"] = {0, 0, 0};
  expect_bad_space(d, "dimension 'view': unknown field 'centre' for kind camera_orbit");
  d = demo_space();
  d["image"]["depth"] = 3;
  expect_bad_space(d, "unknown field 'image.depth'");
  d = demo_space();
  d["version"] = 2;
  expect_bad_space(d, "unsupported version 2 (this reader knows version 1)");
  d = demo_space();
  d.erase("version");
  expect_bad_space(d, "missing required field 'version'");
  d = demo_space();
  d.erase("scene");
  expect_bad_space(d, "missing required field 'scene'");
  d = demo_space();
  d["image"]["width"] = "640";
  expect_bad_space(d, "field 'image.width' must be an integer from 1 to 32768, not \"640\"");
  d = demo_space();
  d["block"] = {8, 0, 8, 8};
  expect_bad_space(d, "field 'block[1]' must be an integer >= 1, not 0");
  d = demo_space();
  d["block"] = {8, 8};
  expect_bad_space(d, "field 'block' must be an array with one size per dimension (4)");
  d = demo_space();
  d["dimensions"][1]["name"] = "view";
  expect_bad_space(d, "dimension name 'view' is used twice");
  d = demo_space();
  d["dimensions"][0].erase("center");
  expect_bad_space(d, "dimension 'view': missing required field 'center'");
  d = demo_space();
  d["dimensions"][3]["axis"] = {0, 0, 0};
  expect_bad_space(d, "dimension 'spin': field 'axis' must not be the zero vector");
  d = demo_space();
  d["dimensions"][2].erase("name");
  expect_bad_space(d, "dimensions[2]: missing required field 'name'");
  d = demo_space();
  d["dimensions"] = json::array();
  expect_bad_space(d, "field 'dimensions' must be a non-empty array");
  // Names are checked against the scene when binding.
  d = demo_space();
  d["dimensions"][2]["animation"] = "lfit";
  expect_bad_space(d, "dimension 't': unknown animation 'lfit' (the scene has: lift)", true);
  d = demo_space();
  d["dimensions"][1]["light"] = "sun";
  expect_bad_space(d, "dimension 'light': unknown light 'sun' (lights, by node name: swing)", true);
  d = demo_space();
  d["dimensions"][3]["node"] = "urn";
  expect_bad_space(d, "dimension 'spin': unknown node 'urn'", true);
  d = demo_space();
  d["camera"] = "eye";
  expect_bad_space(d, "field 'camera': the scene has no camera node 'eye' (cameras: camera)", true);
}

// demo_scene() with objects: a chrome vase, a glossy tile floor, rough walls, glass and a lamp.
Scene scene_with_materials() {
  Scene s = demo_scene();
  const auto material = [&](const char* name, float metallic, float roughness) {
    Material m;
    m.name = name;
    m.metallic = metallic;
    m.roughness = roughness;
    s.materials.push_back(m);
    return static_cast<int>(s.materials.size() - 1);
  };
  const int chrome = material("chrome", 1.0f, 0.05f), tiles = material("tiles", 0.0f, 0.15f);
  const int paint = material("paint", 0.0f, 0.9f), rough_metal = material("brushed", 1.0f, 0.8f);
  const int glass = material("glass", 0.0f, 0.0f), lamp = material("lamp", 1.0f, 0.1f);
  s.materials[size_t(glass)].transmission = 1.0f;
  s.materials[size_t(lamp)].emissive = glm::vec3(4.0f);
  const std::pair<const char*, int> objects[] = {{"vase", chrome},     {"floor", tiles}, {"walls", paint},
                                                 {"pan", rough_metal}, {"cup", glass},   {"lamp", lamp}};
  for (const auto& [name, m] : objects) s.objects.push_back(Object{.name = name, .node = 1, .material = m, .mesh = {}});
  return s;
}

TEST(ParameterSpace, ReflectorsAreTheSmoothOpaqueObjectsUnlessListed) {
  const Scene scene = scene_with_materials();
  ParameterSpace space = parse(demo_space());
  space.bind(scene);
  std::vector<std::string> chosen;
  for (const EnvironmentMapObject& e : space.environment_maps()) chosen.push_back(e.object);
  EXPECT_EQ(chosen, (std::vector<std::string>{"vase", "floor"}))
      << "metallic or smooth, opaque, not emissive, roughness at most 0.5";

  json d = demo_space();
  d["envmap"] = json::array({"walls", {{"object", "vase"}, {"near", {"floor", "cup"}}}});
  space = parse(d);
  space.bind(scene);
  ASSERT_EQ(space.environment_maps().size(), 2u);
  EXPECT_EQ(space.environment_maps()[0].object, "walls");
  EXPECT_EQ(space.environment_maps()[0].index, 2);
  EXPECT_TRUE(space.environment_maps()[0].near_indices.empty());
  EXPECT_EQ(space.environment_maps()[1].index, 0);
  EXPECT_EQ(space.environment_maps()[1].near_indices, (std::vector<int>{1, 4}));

  d["envmap"] = json::array();
  space = parse(d);
  space.bind(scene);
  EXPECT_TRUE(space.environment_maps().empty()) << "an empty list turns environment maps off";
}

TEST(ParameterSpace, EnvironmentMapObjectsMustBeInTheScene) {
  const auto expect_bad = [](const json& envmap, const std::string& needle) {
    json d = demo_space();
    d["envmap"] = envmap;
    try {
      ParameterSpace space = parse(d);
      space.bind(scene_with_materials());
      ADD_FAILURE() << "expected a bad-input error containing '" << needle << "'";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::BadInput) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("/spaces/space.json"), std::string::npos) << e.what();
    }
  };
  expect_bad(json::array({"teapot"}), "field 'envmap': reflector 'teapot' is not an object of the scene");
  expect_bad(json::array({{{"object", "vase"}, {"near", {"stool"}}}}),
             "field 'envmap': near object of 'vase' 'stool' is not an object of the scene");
  expect_bad(json::array({{{"object", "vase"}, {"near", {"vase"}}}}), "'vase' lists itself as a near object");
  expect_bad(json::array({"vase", "vase"}), "field 'envmap' lists 'vase' twice");
  expect_bad("vase", "field 'envmap' must be an array of object names");
  expect_bad(json::array({7}), "field 'envmap[0]' must be an object name, not 7");
  expect_bad(json::array({{{"object", "vase"}, {"far", {}}}}), "field 'envmap[0]' has unknown field 'far'");
}

TEST(ParameterSpace, MalformedJsonIsBadInput) {
  try {
    ParameterSpace::parse("{\"version\": 1,\n \"scene\": ", "/spaces", "/spaces/space.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("not valid JSON: parse error at line 2"), std::string::npos) << e.what();
  }
}

TEST(SampleList, ParsesRangesAndIndices) {
  const std::vector<size_t> s = parse_sample_list("0-15,40", 41);
  ASSERT_EQ(s.size(), 17u);
  EXPECT_EQ(s.front(), 0u);
  EXPECT_EQ(s[15], 15u);
  EXPECT_EQ(s.back(), 40u);
  EXPECT_EQ(parse_sample_list(" 3, 1-2 ,2", 4), (std::vector<size_t>{1, 2, 3}));
  EXPECT_EQ(parse_sample_list("7", 8), (std::vector<size_t>{7}));
}

TEST(SampleList, RejectsBadLists) {
  for (const char* bad : {"", " ", "5-2", "41", "0-41", "a", "1,,2", "-3", "3-", "1.5", "2 3"}) {
    try {
      parse_sample_list(bad, 41);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::Usage) << bad;
    }
  }
  try {
    parse_sample_list("0-15,40", 32);
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "sample list '0-15,40': sample 40 is out of range (the space has 32 samples, 0-31)");
  }
}

}  // namespace
}  // namespace rayfold
