#include "tests/support/test_scenes.h"

#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

namespace rayfold::test {
namespace {

void add_flat_triangle(Mesh& mesh, glm::vec3 a, glm::vec3 b, glm::vec3 c) {
  const glm::vec3 n = glm::cross(b - a, c - a);
  if (!(glm::length(n) > 0.0f)) return;  // the poles' degenerate triangles
  const auto base = static_cast<uint32_t>(mesh.positions.size());
  for (const glm::vec3& p : {a, b, c}) {
    mesh.positions.push_back(p);
    mesh.normals.push_back(glm::normalize(n));
    mesh.uvs.emplace_back(0.5f, 0.5f);
  }
  mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2});
}

}  // namespace

Mesh make_flat_sphere(float radius, int segments, int rings) {
  auto point = [&](int s, int r) {
    const float theta = std::numbers::pi_v<float> * static_cast<float>(r) / static_cast<float>(rings);
    const float phi = 2.0f * std::numbers::pi_v<float> * static_cast<float>(s) / static_cast<float>(segments);
    return radius * glm::vec3(std::sin(theta) * std::cos(phi), std::cos(theta), -std::sin(theta) * std::sin(phi));
  };
  Mesh mesh;
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const glm::vec3 a = point(s, r), b = point(s, r + 1), c = point(s + 1, r + 1), d = point(s + 1, r);
      // Counter-clockwise seen from outside.
      add_flat_triangle(mesh, a, b, c);
      add_flat_triangle(mesh, a, c, d);
    }
  }
  return mesh;
}

Mesh make_box(glm::vec3 lo, glm::vec3 hi) {
  Mesh mesh;
  auto quad = [&](glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d) {
    add_flat_triangle(mesh, a, b, c);
    add_flat_triangle(mesh, a, c, d);
  };
  const glm::vec3 p000(lo.x, lo.y, lo.z), p100(hi.x, lo.y, lo.z), p010(lo.x, hi.y, lo.z), p110(hi.x, hi.y, lo.z);
  const glm::vec3 p001(lo.x, lo.y, hi.z), p101(hi.x, lo.y, hi.z), p011(lo.x, hi.y, hi.z), p111(hi.x, hi.y, hi.z);
  quad(p001, p101, p111, p011);  // +z
  quad(p100, p000, p010, p110);  // -z
  quad(p101, p100, p110, p111);  // +x
  quad(p000, p001, p011, p010);  // -x
  quad(p011, p111, p110, p010);  // +y
  quad(p000, p100, p101, p001);  // -y
  return mesh;
}

Mesh make_quad(float half_width, float half_height) {
  Mesh mesh;
  mesh.positions = {{-half_width, -half_height, 0.0f},
                    {half_width, -half_height, 0.0f},
                    {half_width, half_height, 0.0f},
                    {-half_width, half_height, 0.0f}};
  mesh.normals.assign(4, glm::vec3(0.0f, 0.0f, 1.0f));
  mesh.uvs = {{0.0f, 1.0f}, {1.0f, 1.0f}, {1.0f, 0.0f}, {0.0f, 0.0f}};
  mesh.indices = {0, 1, 2, 0, 2, 3};
  return mesh;
}

Material lambert(glm::vec3 albedo) {
  Material m;
  m.name = "lambert";
  m.base_color = glm::vec4(albedo, 1.0f);
  m.metallic = 0.0f;
  m.roughness = 1.0f;
  m.ior = 1.0f;
  return m;
}

Material emitter(glm::vec3 radiance, glm::vec3 albedo) {
  Material m = lambert(albedo);
  m.name = "emitter";
  m.emissive = radiance;
  return m;
}

Material mirror(glm::vec3 reflectance) {
  Material m;
  m.name = "mirror";
  m.base_color = glm::vec4(reflectance, 1.0f);
  m.metallic = 1.0f;
  m.roughness = 0.0f;
  return m;
}

Material glass(float ior) {
  Material m;
  m.name = "glass";
  m.base_color = glm::vec4(1.0f);
  m.metallic = 0.0f;
  m.roughness = 0.0f;
  m.transmission = 1.0f;
  m.ior = ior;
  return m;
}

int add_object(Scene& scene, const std::string& name, Mesh mesh, Material material, glm::mat4 transform) {
  Node node;
  node.name = name;
  node.matrix = transform;
  scene.nodes.push_back(node);
  scene.materials.push_back(std::move(material));
  Object object;
  object.name = name;
  object.node = static_cast<int>(scene.nodes.size()) - 1;
  object.material = static_cast<int>(scene.materials.size()) - 1;
  object.mesh = std::move(mesh);
  scene.objects.push_back(std::move(object));
  scene.update_world_transforms();
  return static_cast<int>(scene.objects.size()) - 1;
}

int add_camera(Scene& scene, glm::vec3 eye, glm::vec3 target, float yfov) {
  Node node;
  node.name = "camera";
  node.matrix = glm::inverse(glm::lookAt(eye, target, glm::vec3(0.0f, 1.0f, 0.0f)));
  scene.nodes.push_back(node);
  Camera camera;
  camera.name = "camera";
  camera.node = static_cast<int>(scene.nodes.size()) - 1;
  camera.yfov = yfov;
  camera.znear = 0.01f;
  scene.cameras.push_back(camera);
  scene.update_world_transforms();
  return static_cast<int>(scene.cameras.size()) - 1;
}

void add_directional_light(Scene& scene, glm::vec3 towards_light, float lux) {
  Node node;
  node.name = "sun";
  // A node at the light's side looking at the origin: its −Z, the light's direction, points away from it.
  node.matrix = glm::inverse(glm::lookAt(towards_light, glm::vec3(0.0f), glm::vec3(0.0f, 1.0f, 0.0f)));
  scene.nodes.push_back(node);
  Light light;
  light.name = "sun";
  light.node = static_cast<int>(scene.nodes.size()) - 1;
  light.type = LightType::Directional;
  light.intensity = lux;
  scene.lights.push_back(light);
  scene.update_world_transforms();
}

int add_point_light(Scene& scene, glm::vec3 position, glm::vec3 intensity, float sphere_radius) {
  Node node;
  node.name = "light";
  node.translation = position;
  scene.nodes.push_back(node);
  Light light;
  light.name = "light";
  light.node = static_cast<int>(scene.nodes.size()) - 1;
  light.type = LightType::Point;
  light.color = intensity;
  light.intensity = 1.0f;
  light.sphere_radius = sphere_radius;
  scene.lights.push_back(light);
  scene.update_world_transforms();
  return static_cast<int>(scene.lights.size()) - 1;
}

}  // namespace rayfold::test
