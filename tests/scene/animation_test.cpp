// Animation sampling and camera matrices on hand-built scenes.

#include <cmath>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include "engine/core/error.h"
#include "engine/scene/scene.h"

namespace rayfold {
namespace {

// One node and one single-channel animation "a" on it.
Scene animated(AnimatedPath path, Interpolation interpolation, std::vector<float> times,
               std::vector<glm::vec4> values) {
  Scene scene;
  scene.nodes.resize(1);
  scene.nodes[0].name = "n";
  Animation a;
  a.name = "a";
  AnimationChannel c;
  c.node = 0;
  c.path = path;
  c.interpolation = interpolation;
  c.times = std::move(times);
  c.values = std::move(values);
  a.start_time = c.times.front();
  a.end_time = c.times.back();
  a.channels.push_back(std::move(c));
  scene.animations.push_back(std::move(a));
  return scene;
}

glm::vec4 quat_xyzw(glm::quat q) { return glm::vec4(q.x, q.y, q.z, q.w); }

TEST(Animation, LinearTranslationMidpointIsExact) {
  Scene s = animated(AnimatedPath::Translation, Interpolation::Linear, {0.0f, 2.0f},
                     {glm::vec4(0, 0, 0, 0), glm::vec4(2, 4, 6, 0)});
  s.apply_animation("a", 1.0f);
  EXPECT_EQ(s.nodes[0].translation, glm::vec3(1, 2, 3));
  EXPECT_EQ(glm::vec3(s.nodes[0].world[3]), glm::vec3(1, 2, 3));
  s.apply_animation("a", 7.0f);  // clamped to the end
  EXPECT_EQ(s.nodes[0].translation, glm::vec3(2, 4, 6));
}

TEST(Animation, LinearRotationIsSlerpTheShortWay) {
  const glm::quat q90 = glm::angleAxis(glm::radians(90.0f), glm::vec3(0, 1, 0));
  // The second key is stored negated: the same rotation, and slerp must not go the long way.
  Scene s =
      animated(AnimatedPath::Rotation, Interpolation::Linear, {0.0f, 1.0f}, {glm::vec4(0, 0, 0, 1), -quat_xyzw(q90)});
  s.apply_animation("a", 0.25f);
  const glm::quat expected = glm::angleAxis(glm::radians(22.5f), glm::vec3(0, 1, 0));
  EXPECT_NEAR(std::abs(glm::dot(s.nodes[0].rotation, expected)), 1.0f, 1e-6f);
  EXPECT_NEAR(glm::length(s.nodes[0].rotation), 1.0f, 1e-6f);
}

TEST(Animation, StepHoldsTheEarlierKey) {
  Scene s = animated(AnimatedPath::Scale, Interpolation::Step, {0.0f, 1.0f, 2.0f},
                     {glm::vec4(1, 1, 1, 0), glm::vec4(2, 2, 2, 0), glm::vec4(3, 3, 3, 0)});
  s.apply_animation("a", 0.999f);
  EXPECT_EQ(s.nodes[0].scale, glm::vec3(1));
  s.apply_animation("a", 1.0f);
  EXPECT_EQ(s.nodes[0].scale, glm::vec3(2));
  s.apply_animation("a", 1.5f);
  EXPECT_EQ(s.nodes[0].scale, glm::vec3(2));
  s.apply_animation("a", 2.0f);
  EXPECT_EQ(s.nodes[0].scale, glm::vec3(3));
}

TEST(Animation, CubicSplineHitsKeysAndFollowsHermite) {
  // Keys (in-tangent, value, out-tangent): tangents must not move the endpoints.
  const glm::vec4 v0(0, 0, 0, 0), v1(4, 2, 0, 0), m0(8, 0, 0, 0), m1(0, -8, 0, 0);
  Scene s = animated(AnimatedPath::Translation, Interpolation::CubicSpline, {1.0f, 3.0f},
                     {glm::vec4(99), v0, m0, m1, v1, glm::vec4(99)});
  s.apply_animation("a", 3.0f);
  EXPECT_EQ(s.nodes[0].translation, glm::vec3(v1));
  s.apply_animation("a", 1.0f);
  EXPECT_EQ(s.nodes[0].translation, glm::vec3(v0));
  // At s = 1/2 over a 2 s segment: ½v0 + ⅛·2·m0 + ½v1 − ⅛·2·m1.
  s.apply_animation("a", 2.0f);
  const glm::vec3 expected = glm::vec3(0.5f * v0 + 0.25f * m0 + 0.5f * v1 - 0.25f * m1);
  EXPECT_NEAR(glm::length(s.nodes[0].translation - expected), 0.0f, 1e-6f);
}

TEST(Animation, UnknownNameIsBadInput) {
  Scene s = animated(AnimatedPath::Translation, Interpolation::Linear, {0.0f}, {glm::vec4(0)});
  try {
    s.apply_animation("nope", 0.0f);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    EXPECT_STREQ(e.what(), "unknown animation 'nope' (the scene has: a)");
  }
}

TEST(Animation, WorldTransformsCompose) {
  Scene s;
  s.nodes.resize(2);
  s.nodes[0].translation = glm::vec3(1, 0, 0);
  s.nodes[0].rotation = glm::angleAxis(glm::radians(90.0f), glm::vec3(0, 0, 1));
  s.nodes[0].children = {1};
  s.nodes[1].parent = 0;
  s.nodes[1].translation = glm::vec3(1, 0, 0);
  s.nodes[1].scale = glm::vec3(2);
  s.update_world_transforms();
  // The child's local +X becomes the parent's +Y, then the parent moves by +X.
  const glm::vec3 p(s.nodes[1].world * glm::vec4(0.5f, 0, 0, 1));
  EXPECT_NEAR(glm::length(p - glm::vec3(1, 2, 0)), 0.0f, 1e-6f);
}

// A camera at `position` turned by `rotation`: glTF cameras look down their local −Z.
Scene camera_scene(glm::vec3 position, glm::quat rotation, float zfar) {
  Scene s;
  s.nodes.resize(1);
  s.nodes[0].translation = position;
  s.nodes[0].rotation = rotation;
  Camera c;
  c.node = 0;
  c.yfov = 0.8f;
  c.aspect_ratio = 1.5f;
  c.znear = 0.1f;
  c.zfar = zfar;
  s.cameras.push_back(c);
  s.update_world_transforms();
  return s;
}

glm::vec3 project(const Scene& s, glm::vec3 p) {
  const glm::vec4 clip = s.projection_matrix(s.cameras[0], 2.0f) * s.view_matrix(s.cameras[0]) * glm::vec4(p, 1.0f);
  return glm::vec3(clip) / clip.w;
}

TEST(Projection, LookDirectionProjectsToTheCentre) {
  const glm::quat r = glm::angleAxis(0.7f, glm::normalize(glm::vec3(1, 2, 0.5f)));
  const glm::vec3 eye(1, 2, 3);
  const glm::vec3 forward = r * glm::vec3(0, 0, -1), up = r * glm::vec3(0, 1, 0), right = r * glm::vec3(1, 0, 0);
  for (float zfar : {50.0f, 0.0f}) {
    const Scene s = camera_scene(eye, r, zfar);
    const glm::vec3 centre = project(s, eye + 5.0f * forward);
    EXPECT_NEAR(centre.x, 0.0f, 1e-5f);
    EXPECT_NEAR(centre.y, 0.0f, 1e-5f);
    EXPECT_GT(centre.z, 0.0f);
    EXPECT_LT(centre.z, 1.0f);
    // Vulkan: depth 0 at the near plane, 1 at the far plane (or approaching it when infinite).
    EXPECT_NEAR(project(s, eye + 0.1f * forward).z, 0.0f, 1e-5f);
    if (zfar > 0.0f) EXPECT_NEAR(project(s, eye + zfar * forward).z, 1.0f, 1e-5f);
    else EXPECT_NEAR(project(s, eye + 1e5f * forward).z, 1.0f, 1e-5f);
    // Up in the world is up in the image, which in Vulkan is −y; right is +x.
    EXPECT_LT(project(s, eye + 5.0f * forward + up).y, 0.0f);
    EXPECT_GT(project(s, eye + 5.0f * forward + right).x, 0.0f);
    // The camera's own aspect ratio (1.5) wins over the image's (2): the frustum edge is at x = 1.
    const float half_width = 5.0f * std::tan(0.4f) * 1.5f;
    EXPECT_NEAR(project(s, eye + 5.0f * forward + half_width * right).x, 1.0f, 1e-5f);
  }
}

}  // namespace
}  // namespace rayfold
