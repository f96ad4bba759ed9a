// Viewpoint dimensions, decided when a space is bound to its scene: a dimension that moves
// nothing but the camera (camera_orbit, or an animation of nodes whose subtrees hold only the
// camera) is one; one that also moves an object or a light is not, and says what it moves.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "engine/core/error.h"
#include "engine/scene/parameter_space.h"
#include "tests/support/expect_error.h"

namespace rayfold {
namespace {
using nlohmann::json;

// Nodes: 0 "rig" (parent of the camera), 1 "camera", 2 "vase" (an object), 3 "dolly" (parent of
// the camera's rig and the vase), 4 "swing" (a light). Animations move each of them.
Scene scene() {
  Scene s;
  s.nodes.resize(5);
  const char* names[] = {"rig", "camera", "vase", "dolly", "swing"};
  for (size_t n = 0; n < 5; ++n) s.nodes[n].name = names[n];
  s.nodes[0].children = {1};
  s.nodes[1].parent = 0;
  s.nodes[3].children = {0, 2};
  s.nodes[0].parent = 3;
  s.nodes[2].parent = 3;
  s.nodes[1].translation = glm::vec3(0, 0, 5);
  Camera c;
  c.name = "camera";
  c.node = 1;
  s.cameras.push_back(c);
  Object vase;
  vase.name = "vase";
  vase.node = 2;
  s.objects.push_back(vase);
  Light l;
  l.name = "swing";
  l.node = 4;
  s.lights.push_back(l);
  const auto animate = [&](const std::string& name, std::vector<int> nodes) {
    Animation a;
    a.name = name;
    a.end_time = 1.0f;
    for (int node : nodes) {
      AnimationChannel ch;
      ch.node = node;
      ch.times = {0.0f, 1.0f};
      ch.values = {glm::vec4(0, 0, 0, 0), glm::vec4(1, 0, 0, 0)};
      a.channels.push_back(ch);
    }
    s.animations.push_back(a);
  };
  animate("camera_path", {1});
  animate("rig_path", {0});
  animate("camera_and_vase", {1, 2});
  animate("dolly_path", {3});
  animate("swing_path", {4});
  animate("nothing", {});
  s.update_world_transforms();
  return s;
}

ParameterSpace space_of(const json& dimensions) {
  const json doc = {{"version", 1},
                    {"scene", "s.glb"},
                    {"image", {{"width", 8}, {"height", 6}}},
                    {"dimensions", dimensions}};
  return ParameterSpace::parse(doc.dump(), "/spaces", "/spaces/space.json");
}

json animation(const std::string& name, const std::string& animation) {
  return {{"name", name}, {"kind", "animation"}, {"samples", 2}, {"animation", animation}};
}

TEST(Viewpoint, CameraOrbitAndCameraOnlyAnimationsAreViewpoints) {
  ParameterSpace space = space_of(json::array({
      {{"name", "orbit"},
       {"kind", "camera_orbit"},
       {"samples", 2},
       {"center", {0, 0, 0}},
       {"axis", {0, 1, 0}},
       {"start_deg", -10},
       {"end_deg", 10}},
      animation("path", "camera_path"),
      animation("rig", "rig_path"),
  }));
  space.bind(scene());
  for (const Dimension& d : space.dimensions()) {
    EXPECT_TRUE(d.viewpoint) << d.name;
    EXPECT_EQ(d.moves, std::vector<std::string>{"camera 'camera'"}) << d.name;
  }
}

TEST(Viewpoint, AnAnimationThatAlsoMovesAnObjectOrALightIsNot) {
  ParameterSpace space = space_of(json::array({
      animation("both", "camera_and_vase"),
      animation("dolly", "dolly_path"),
      animation("swing", "swing_path"),
      {{"name", "spin"},
       {"kind", "node_rotation"},
       {"samples", 2},
       {"node", "vase"},
       {"axis", {0, 1, 0}},
       {"start_deg", 0},
       {"end_deg", 90}},
  }));
  space.bind(scene());
  const std::vector<Dimension>& d = space.dimensions();
  for (const Dimension& dim : d) EXPECT_FALSE(dim.viewpoint) << dim.name;
  EXPECT_EQ(d[0].moves, (std::vector<std::string>{"camera 'camera'", "object 'vase'"}));
  EXPECT_EQ(d[1].moves, (std::vector<std::string>{"camera 'camera'", "object 'vase'"}));  // a parent of both
  EXPECT_EQ(d[2].moves, (std::vector<std::string>{"light 'swing'"}));
  EXPECT_EQ(d[3].moves, (std::vector<std::string>{"object 'vase'"}));
}

TEST(Viewpoint, AnAnimationWithNoChannelsIsRefusedAtBind) {
  ParameterSpace space = space_of(json::array({animation("still", "nothing")}));
  const Error e = test::expect_error([&] { space.bind(scene()); });
  EXPECT_EQ(e.kind(), ErrorKind::BadInput);
  EXPECT_STREQ(
      e.what(),
      "dimension 'still': animation 'nothing' has no channels, so it changes nothing (file '/spaces/space.json')");
}

}  // namespace
}  // namespace rayfold
