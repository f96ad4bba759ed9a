#pragma once
// The scene as Rayfold sees it: a glTF 2.0 node hierarchy reduced to what rendering and
// inference need. An *object* is one mesh primitive on a node, with its own texture domain
// (TEXCOORD_0) and material; lights and cameras hang off nodes too, so an animation or a
// parameter dimension that moves a node moves whatever is attached to it.

#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "engine/image/image.h"

namespace rayfold {

struct Mesh {
  std::vector<glm::vec3> positions;  // object space
  std::vector<glm::vec3> normals;    // object space, unit length
  std::vector<glm::vec2> uvs;        // TEXCOORD_0, glTF convention (v down from the top row)
  std::vector<uint32_t> indices;     // triangle list

  size_t triangle_count() const { return indices.size() / 3; }
};

struct Texture {
  std::string name;
  Image image;       // values as stored in the file, 0..1
  bool srgb = true;  // base-colour and emissive textures are sRGB-encoded per glTF
};

struct Material {
  std::string name;
  glm::vec4 base_color{1.0f};   // linear
  int base_color_texture = -1;  // index into Scene::textures
  float metallic = 1.0f;
  float roughness = 1.0f;
  float transmission = 0.0f;  // KHR_materials_transmission
  float ior = 1.5f;           // KHR_materials_ior
  // KHR_materials_volume (thickness is a rasterizer's approximation and is not kept): light
  // travelling a distance d inside keeps attenuation_color^(d / attenuation_distance) (Beer).
  glm::vec3 attenuation_color{1.0f};  // linear
  float attenuation_distance = std::numeric_limits<float>::infinity();
  glm::vec3 emissive{0.0f};  // linear radiance scale (factor × emissive_strength)
  int emissive_texture = -1;

  bool is_emissive() const { return emissive.x > 0.0f || emissive.y > 0.0f || emissive.z > 0.0f; }
};

// Schlick's terms of a material's reflection lobe toward the mirror direction,
// F(θ) = f0 + (f90 − f0)·(1 − cos θ)⁵, as the renderer's BSDF weighs the lobe (engine/trace/bsdf.cpp:
// a dielectric coat of f0 = ((ior − 1)/(ior + 1))², f90 = min(1, 50·f0), plus the metal's base
// colour toward white). The player modulates a reflector's environment maps by it. `base` is the
// base colour at the surface (the factor, or the factor times its texture).
struct SchlickTerms {
  glm::vec3 f0{0.0f}, f90{0.0f};
};
SchlickTerms reflection_schlick(const Material& material, glm::vec3 base);

struct Node {
  std::string name;
  int parent = -1;
  std::vector<int> children;
  // Local transform: either TRS (animatable) or a fixed matrix from the file.
  glm::vec3 translation{0.0f};
  glm::quat rotation{1.0f, 0.0f, 0.0f, 0.0f};
  glm::vec3 scale{1.0f};
  std::optional<glm::mat4> matrix;
  glm::mat4 world{1.0f};  // filled by Scene::update_world_transforms()

  glm::mat4 local() const;
};

struct Object {
  std::string name;  // the node's name; "<node>.<k>" when a mesh has several primitives
  int node = -1;
  int material = -1;  // index into Scene::materials; -1 = glTF default material
  Mesh mesh;
};

enum class LightType { Point, Spot, Directional };

struct Light {
  std::string name;
  int node = -1;
  LightType type = LightType::Point;
  glm::vec3 color{1.0f};
  float intensity = 1.0f;      // W/sr (point, spot) or W/m^2 (directional): glTF cd or lux / 683
  float range = 0.0f;          // 0 = infinite
  float sphere_radius = 0.0f;  // extras.rayfold.sphere_light_radius; > 0 makes a spherical light
  float inner_cone = 0.0f;
  float outer_cone = 0.7853982f;
};

struct Camera {
  std::string name;
  int node = -1;
  float yfov = 0.8f;          // radians
  float aspect_ratio = 0.0f;  // 0 = use the image's
  float znear = 0.01f;
  float zfar = 0.0f;  // 0 = infinite
};

enum class Interpolation { Step, Linear, CubicSpline };
enum class AnimatedPath { Translation, Rotation, Scale };

struct AnimationChannel {
  int node = -1;
  AnimatedPath path = AnimatedPath::Translation;
  Interpolation interpolation = Interpolation::Linear;
  std::vector<float> times;
  // vec3 for translation/scale, quaternion (x,y,z,w) for rotation; CubicSpline stores
  // (in-tangent, value, out-tangent) per key as glTF does.
  std::vector<glm::vec4> values;
};

struct Animation {
  std::string name;
  std::vector<AnimationChannel> channels;
  float start_time = 0.0f;
  float end_time = 0.0f;
};

class Scene {
 public:
  std::vector<Node> nodes;
  std::vector<Object> objects;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<Light> lights;
  std::vector<Camera> cameras;
  std::vector<Animation> animations;

  // Recomputes every Node::world from the local transforms; call after changing any of them.
  void update_world_transforms();

  // Sets the animated nodes' local transforms to the animation's value at time t (clamped
  // to its range) and updates world transforms. Throws a bad-input Error for an unknown name.
  void apply_animation(const std::string& name, float time);

  const Animation& animation(const std::string& name) const;
  int find_node(const std::string& name) const;  // -1 if absent
  const Object* find_object(const std::string& name) const;

  const Material& material_of(const Object& object) const;
  glm::mat4 object_to_world(const Object& object) const { return nodes[object.node].world; }

  // Camera placement from the node's world transform: glTF cameras look down -Z, +Y up.
  glm::mat4 view_matrix(const Camera& camera) const;
  // Vulkan clip space (y down, depth 0..1), reversed for nothing: depth grows with distance.
  glm::mat4 projection_matrix(const Camera& camera, float image_aspect) const;
  glm::vec3 light_position(const Light& light) const;
  glm::vec3 light_direction(const Light& light) const;  // the direction the light points (-Z)

  size_t triangle_count() const;
};

struct SceneLoadOptions {
  // A mesh without TEXCOORD_0 has no texture domain; refuse it (until automatic charting exists).
  bool require_texcoords = true;
};

// Loads .gltf or .glb, including KHR_draco_mesh_compression meshes. Throws a bad-input
// Error (with the file and, where known, the object) for anything malformed or unsupported.
Scene load_gltf(const std::string& path, const SceneLoadOptions& options = {});
// The same from bytes in memory (a .glb or .gltf); `base_dir` resolves external buffers. Errors
// carry no file: the caller names where the bytes came from.
Scene load_gltf_bytes(std::span<const std::byte> bytes, const std::string& base_dir,
                      const SceneLoadOptions& options = {});

}  // namespace rayfold
