#include "engine/scene/scene.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

#include "engine/core/error.h"

namespace rayfold {

SchlickTerms reflection_schlick(const Material& m, glm::vec3 base) {
  base = glm::clamp(base, 0.0f, 1.0f);
  const float metallic = std::clamp(m.metallic, 0.0f, 1.0f);
  const float dielectric = (1.0f - metallic) * (1.0f - std::clamp(m.transmission, 0.0f, 1.0f));
  const float ior = std::max(m.ior, 1.0f);
  const float r0 = (ior - 1.0f) / (ior + 1.0f);
  const float f0 = r0 * r0, f90 = std::min(1.0f, 50.0f * f0);
  return {glm::vec3(dielectric * f0) + metallic * base, glm::vec3(dielectric * f90 + metallic)};
}

glm::mat4 Node::local() const {
  if (matrix) return *matrix;
  // glTF composes T·R·S, so scale applies first in the node's own frame.
  return glm::translate(glm::mat4(1.0f), translation) * glm::mat4_cast(rotation) * glm::scale(glm::mat4(1.0f), scale);
}

void Scene::update_world_transforms() {
  // Each node is visited once; the state guards against a parent cycle in a hand-built scene
  // (load_gltf rejects cycles, so this is a bug, not bad input).
  enum class State : uint8_t { Pending, Visiting, Done };
  std::vector<State> state(nodes.size(), State::Pending);
  auto visit = [&](auto&& self, size_t i) -> void {
    if (state[i] == State::Done) return;
    if (state[i] == State::Visiting) throw internal_error("node hierarchy has a cycle").for_object(nodes[i].name);
    state[i] = State::Visiting;
    Node& node = nodes[i];
    if (node.parent >= 0) {
      self(self, static_cast<size_t>(node.parent));
      node.world = nodes[static_cast<size_t>(node.parent)].world * node.local();
    } else {
      node.world = node.local();
    }
    state[i] = State::Done;
  };
  for (size_t i = 0; i < nodes.size(); ++i) visit(visit, i);
}

int Scene::find_node(const std::string& name) const {
  for (size_t i = 0; i < nodes.size(); ++i)
    if (nodes[i].name == name) return static_cast<int>(i);
  return -1;
}

const Object* Scene::find_object(const std::string& name) const {
  for (const Object& object : objects)
    if (object.name == name) return &object;
  return nullptr;
}

const Material& Scene::material_of(const Object& object) const {
  // glTF's default material: white, fully metallic and rough (the spec's factor defaults).
  static const Material default_material = [] {
    Material m;
    m.name = "default";
    return m;
  }();
  if (object.material < 0 || static_cast<size_t>(object.material) >= materials.size()) return default_material;
  return materials[static_cast<size_t>(object.material)];
}

glm::mat4 Scene::view_matrix(const Camera& camera) const {
  return glm::inverse(nodes[static_cast<size_t>(camera.node)].world);
}

glm::mat4 Scene::projection_matrix(const Camera& camera, float image_aspect) const {
  // glTF: the camera's own aspect ratio wins; the image's is used only when it has none.
  const float aspect = camera.aspect_ratio > 0.0f ? camera.aspect_ratio : image_aspect;
  const float f = 1.0f / std::tan(0.5f * camera.yfov);
  const float n = camera.znear;
  glm::mat4 p(0.0f);  // glm is column-major: p[column][row]
  p[0][0] = f / aspect;
  p[1][1] = -f;     // Vulkan's clip y points down the image
  p[2][3] = -1.0f;  // w = distance in front of the camera (view space looks down -Z)
  if (camera.zfar > 0.0f) {
    const float far = camera.zfar;
    p[2][2] = -far / (far - n);
    p[3][2] = -far * n / (far - n);
  } else {
    // The limit far → ∞: depth = 1 − near/distance.
    p[2][2] = -1.0f;
    p[3][2] = -n;
  }
  return p;
}

glm::vec3 Scene::light_position(const Light& light) const {
  return glm::vec3(nodes[static_cast<size_t>(light.node)].world[3]);
}

glm::vec3 Scene::light_direction(const Light& light) const {
  return glm::normalize(-glm::vec3(nodes[static_cast<size_t>(light.node)].world[2]));
}

size_t Scene::triangle_count() const {
  size_t count = 0;
  for (const Object& object : objects) count += object.mesh.triangle_count();
  return count;
}

}  // namespace rayfold
