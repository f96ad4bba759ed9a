// rayfold-make-demo OUT_DIR: writes OUT_DIR/demo.glb, the reference demo scene
// (docs/design.md, "Inputs"): a closed room with a wooden table, a mirror vase and a glass cup on
// it, a swinging spherical light and a camera, plus the animations "camera_arc" and "light_swing"
// that sweep the same two parameters as assets/demo/space.json. Everything is generated from fixed
// constants, so every run writes the same bytes.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <numbers>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <tiny_gltf.h>
#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "assets/demo_meshes.h"
#include "assets/demo_textures.h"
#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/log.h"

namespace rayfold::demo {
namespace {

// The room: metres, +Y up, the table at the origin and the camera toward +Z. It is closed on
// all sides so that the mirror and the glass, and the indirect light, always see a room.
constexpr float kRoomLeft = -2.5f, kRoomRight = 2.5f;
constexpr float kRoomBack = -2.5f, kRoomFront = 3.0f;  // deeper in front, behind the camera
constexpr float kWallHeight = 2.8f;
constexpr float kRoomWidth = kRoomRight - kRoomLeft, kRoomDepth = kRoomFront - kRoomBack;
constexpr float kWallLength = 2.0f * (kRoomWidth + kRoomDepth);  // once round the room
constexpr float kCell = 0.5f;                                    // floor, wall and ceiling grid spacing
constexpr float kTableTop = 0.77f;                               // height of the table's upper surface
constexpr float kTopThickness = 0.04f;

// The two parameters. Both placements in the file are the middle of their sweeps, since the
// space's dimensions move nodes relative to where the file puts them.
const glm::vec3 kOrbitCenter{0.0f, 0.8f, 0.0f};
const glm::vec3 kOrbitAxis{0.0f, 1.0f, 0.0f};
constexpr float kOrbitStartDeg = -40.0f, kOrbitEndDeg = 40.0f;
const glm::vec3 kCameraEye{0.0f, 1.45f, 2.45f};
const glm::vec3 kCameraTarget{0.0f, 0.85f, 0.0f};

const glm::vec3 kPendulumPivot{0.0f, 2.7f, 0.0f};
const glm::vec3 kPendulumAxis{0.0f, 0.0f, 1.0f};
constexpr float kRodLength = 0.6f;  // at rest 2.1 m up: the sphere clears the top of the view by 1°
constexpr float kSwingAmplitudeDeg = 35.0f;
constexpr float kSphereLightRadius = 0.08f;

constexpr int kAnimationKeys = 9;

float radians(float degrees) { return degrees * std::numbers::pi_v<float> / 180.0f; }

// ---------------------------------------------------------------------------------------------
// Geometry of the objects, each in its node's local frame.

int cells(float length) { return std::max(1, int(std::lround(length / kCell))); }

MeshData make_floor() {
  // Seen from above, s runs along +X and t toward the back wall; v = 0 is the back edge.
  const UvPatch uv{{0.0f, 1.0f}, {1.0f, 0.0f}, {0.0f, -1.0f}};
  return make_plane({kRoomLeft, 0.0f, kRoomFront}, {kRoomWidth, 0.0f, 0.0f}, {0.0f, 0.0f, -kRoomDepth},
                    cells(kRoomWidth), cells(kRoomDepth), uv);
}

MeshData make_walls() {
  // The four walls, facing into the room, unrolled as one strip: u runs once round the room
  // from the front-left corner (left, back, right, front), so the wallpaper continues round
  // every corner but that one, and v = 0 is the top edge.
  const glm::vec3 up{0.0f, kWallHeight, 0.0f};
  struct Wall {
    glm::vec3 origin, along;  // bottom corner where the strip enters the wall, and its run
  };
  const Wall walls[] = {
      {{kRoomLeft, 0.0f, kRoomFront}, {0.0f, 0.0f, -kRoomDepth}},   // left, front to back
      {{kRoomLeft, 0.0f, kRoomBack}, {kRoomWidth, 0.0f, 0.0f}},     // back, left to right
      {{kRoomRight, 0.0f, kRoomBack}, {0.0f, 0.0f, kRoomDepth}},    // right, back to front
      {{kRoomRight, 0.0f, kRoomFront}, {-kRoomWidth, 0.0f, 0.0f}},  // front, right to left
  };
  MeshData mesh;
  float u = 0.0f;
  for (const Wall& w : walls) {
    const float length = glm::length(w.along);
    const UvPatch uv{{u / kWallLength, 1.0f}, {length / kWallLength, 0.0f}, {0.0f, -1.0f}};
    mesh.append(make_plane(w.origin, w.along, up, cells(length), cells(kWallHeight), uv));
    u += length;
  }
  return mesh;
}

MeshData make_ceiling() {
  // Facing down; seen from below with the back wall at the top of the image, as on the floor.
  const UvPatch uv{{1.0f, 0.0f}, {-1.0f, 0.0f}, {0.0f, 1.0f}};
  // Nothing looks at it closely, so it gets a coarser grid.
  return make_plane({kRoomLeft, kWallHeight, kRoomBack}, {kRoomWidth, 0.0f, 0.0f}, {0.0f, 0.0f, kRoomDepth},
                    cells(kRoomWidth) / 2, cells(kRoomDepth) / 2, uv);
}

MeshData make_table_top() { return make_box({1.2f, kTopThickness, 0.8f}, 0.2f); }

MeshData make_table_stand() {
  // A turned pedestal: a bevelled foot, a waisted column and a flared head that carries the top.
  const glm::vec2 foot[] = {{0.0f, 0.0f}, {0.26f, 0.0f}, {0.26f, 0.02f}, {0.23f, 0.04f}};
  const glm::vec2 neck[] = {{0.23f, 0.04f}, {0.10f, 0.058f}, {0.06f, 0.085f}, {0.045f, 0.14f}};
  const glm::vec2 head[] = {{0.045f, 0.60f}, {0.05f, 0.655f}, {0.085f, 0.69f}, {0.14f, 0.71f}};
  std::vector<glm::vec2> profile(std::begin(foot), std::end(foot) - 1);
  for (glm::vec2 p : sample_smooth_curve(neck, 2)) profile.push_back(p);
  for (glm::vec2 p : sample_smooth_curve(head, 2)) profile.push_back(p);
  profile.push_back({0.14f, kTableTop - kTopThickness});
  profile.push_back({0.0f, kTableTop - kTopThickness});
  return make_surface_of_revolution(profile, 32, 40.0f);
}

MeshData make_vase() {
  // A closed shell: the base, the outer wall up to a rolled lip, and a short inner neck that
  // ends in a plug, so the mirror has no open edges for rays to slip through.
  std::vector<glm::vec2> profile{{0.0f, 0.0f}, {0.046f, 0.0f}};
  const glm::vec2 outer[] = {{0.050f, 0.006f}, {0.072f, 0.04f}, {0.088f, 0.10f},  {0.080f, 0.16f},
                             {0.052f, 0.215f}, {0.034f, 0.25f}, {0.033f, 0.275f}, {0.045f, 0.30f}};
  for (glm::vec2 p : sample_smooth_curve(outer, 2)) profile.push_back(p);
  const glm::vec2 lip_centre{0.0415f, 0.30f};
  const float lip_radius = 0.0035f;
  for (int k = 1; k <= 6; ++k) {
    const float a = std::numbers::pi_v<float> * float(k) / 6.0f;
    profile.push_back(lip_centre + lip_radius * glm::vec2(std::cos(a), std::sin(a)));
  }
  profile.push_back({0.031f, 0.28f});
  profile.push_back({0.0295f, 0.255f});
  profile.push_back({0.0f, 0.25f});
  for (glm::vec2& p : profile) p *= 1.3f;  // drawn 30 cm tall; 39 cm reads better from the camera
  return make_surface_of_revolution(profile, 48, 40.0f);
}

MeshData make_cup() {
  // A tumbler with 4 mm walls and an 8 mm base; the walls are subdivided because hybrid
  // rendering traces refraction at the vertices.
  std::vector<glm::vec2> profile{{0.0f, 0.0f}, {0.034f, 0.0f}, {0.037f, 0.003f}};
  const glm::vec2 outer_top{0.044f, 0.095f}, inner_top{0.040f, 0.095f};
  for (int k = 1; k <= 4; ++k) profile.push_back(glm::mix(glm::vec2(0.037f, 0.003f), outer_top, float(k) / 4.0f));
  const glm::vec2 lip_centre = 0.5f * (outer_top + inner_top);
  const float lip_radius = 0.5f * (outer_top.x - inner_top.x);
  for (int k = 1; k <= 5; ++k) {
    const float a = std::numbers::pi_v<float> * float(k) / 5.0f;
    profile.push_back(lip_centre + lip_radius * glm::vec2(std::cos(a), std::sin(a)));
  }
  const glm::vec2 inner_bottom{0.0345f, 0.012f};
  for (int k = 1; k <= 4; ++k) profile.push_back(glm::mix(inner_top, inner_bottom, float(k) / 4.0f));
  profile.push_back({0.031f, 0.008f});
  profile.push_back({0.0f, 0.008f});
  for (glm::vec2& p : profile) p *= 1.2f;  // drawn 10 cm tall, made 12 cm
  return make_surface_of_revolution(profile, 48, 40.0f);
}

// ---------------------------------------------------------------------------------------------
// Placements.

// The rotation that turns a glTF camera (looking down -Z, +Y up) toward `target`.
glm::quat look_at(glm::vec3 eye, glm::vec3 target) {
  const glm::vec3 forward = glm::normalize(target - eye);
  const glm::vec3 right = glm::normalize(glm::cross(forward, glm::vec3(0.0f, 1.0f, 0.0f)));
  const glm::vec3 up = glm::cross(right, forward);
  return glm::normalize(glm::quat_cast(glm::mat3(right, up, -forward)));
}

struct Placement {
  glm::vec3 translation;
  glm::quat rotation;
};

// The camera's rigid placement turned by `degrees` about the orbit axis through its centre.
Placement camera_on_arc(float degrees) {
  const glm::quat turn = glm::angleAxis(radians(degrees), kOrbitAxis);
  return {kOrbitCenter + turn * (kCameraEye - kOrbitCenter), turn * look_at(kCameraEye, kCameraTarget)};
}

glm::vec3 light_on_pendulum(float degrees) {
  const glm::quat turn = glm::angleAxis(radians(degrees), kPendulumAxis);
  return kPendulumPivot + turn * glm::vec3(0.0f, -kRodLength, 0.0f);
}

// ---------------------------------------------------------------------------------------------
// Assembling the glTF model; every array lives in one binary buffer.

tinygltf::Value object_value(std::initializer_list<std::pair<const std::string, tinygltf::Value>> members) {
  return tinygltf::Value(tinygltf::Value::Object(members));
}

// The double nearest the float's shortest decimal form, so the JSON says 1.45 and not
// 1.4500000476837158 while still reading back as the same float.
double tidy(float f) {
  const std::string text = fmt::format("{}", f);
  double d = 0.0;
  std::from_chars(text.data(), text.data() + text.size(), d);
  return d;
}

std::vector<double> to_doubles(glm::vec3 v) { return {tidy(v.x), tidy(v.y), tidy(v.z)}; }
std::vector<double> to_doubles(glm::quat q) { return {tidy(q.x), tidy(q.y), tidy(q.z), tidy(q.w)}; }  // glTF order

class GlbBuilder {
 public:
  GlbBuilder() {
    model_.asset.version = "2.0";
    model_.asset.generator = "rayfold-make-demo";
    model_.buffers.emplace_back();
  }

  tinygltf::Model& model() { return model_; }

  // A buffer view over a copy of `bytes`, starting on a 4-byte boundary as accessors require.
  int add_view(const void* bytes, size_t size, int target) {
    std::vector<unsigned char>& data = model_.buffers[0].data;
    data.resize((data.size() + 3) & ~size_t(3), 0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = data.size();
    view.byteLength = size;
    view.target = target;
    const auto* begin = static_cast<const unsigned char*>(bytes);
    data.insert(data.end(), begin, begin + size);
    model_.bufferViews.push_back(view);
    return int(model_.bufferViews.size()) - 1;
  }

  template <typename T>
  int add_accessor(const std::vector<T>& values, int component_type, int type, int target, std::vector<double> min = {},
                   std::vector<double> max = {}) {
    tinygltf::Accessor accessor;
    accessor.bufferView = add_view(values.data(), values.size() * sizeof(T), target);
    accessor.componentType = component_type;
    accessor.type = type;
    accessor.count = values.size();
    accessor.minValues = std::move(min);
    accessor.maxValues = std::move(max);
    model_.accessors.push_back(accessor);
    return int(model_.accessors.size()) - 1;
  }

  int add_mesh(const std::string& name, const MeshData& mesh, int material) {
    glm::vec3 lo = mesh.positions.front(), hi = lo;
    for (glm::vec3 p : mesh.positions) {
      lo = glm::min(lo, p);
      hi = glm::max(hi, p);
    }
    tinygltf::Primitive primitive;
    primitive.mode = TINYGLTF_MODE_TRIANGLES;
    primitive.material = material;
    primitive.attributes["POSITION"] = add_accessor(mesh.positions, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3,
                                                    TINYGLTF_TARGET_ARRAY_BUFFER, to_doubles(lo), to_doubles(hi));
    primitive.attributes["NORMAL"] =
        add_accessor(mesh.normals, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, TINYGLTF_TARGET_ARRAY_BUFFER);
    primitive.attributes["TEXCOORD_0"] =
        add_accessor(mesh.uvs, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, TINYGLTF_TARGET_ARRAY_BUFFER);
    // Every demo mesh is small enough for 16-bit indices; larger ones fall back to 32 bits.
    if (mesh.vertex_count() <= 65535) {
      const std::vector<uint16_t> narrow(mesh.indices.begin(), mesh.indices.end());
      primitive.indices = add_accessor(narrow, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR,
                                       TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    } else {
      primitive.indices = add_accessor(mesh.indices, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR,
                                       TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    }
    tinygltf::Mesh gltf_mesh;
    gltf_mesh.name = name;
    gltf_mesh.primitives.push_back(primitive);
    model_.meshes.push_back(gltf_mesh);
    return int(model_.meshes.size()) - 1;
  }

  int add_sampler(int wrap) {
    tinygltf::Sampler sampler;
    sampler.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
    sampler.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
    sampler.wrapS = wrap;
    sampler.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
    model_.samplers.push_back(sampler);
    return int(model_.samplers.size()) - 1;
  }

  // A PNG embedded in the binary chunk, referenced by buffer view rather than by URI.
  int add_texture(const std::string& name, const Rgb8Image& pixels, int sampler) {
    const std::vector<uint8_t> png = encode_png(pixels);
    tinygltf::Image image;
    image.name = name;
    image.mimeType = "image/png";
    image.bufferView = add_view(png.data(), png.size(), 0);
    model_.images.push_back(image);
    tinygltf::Texture texture;
    texture.name = name;
    texture.source = int(model_.images.size()) - 1;
    texture.sampler = sampler;
    model_.textures.push_back(texture);
    return int(model_.textures.size()) - 1;
  }

  int add_material(tinygltf::Material material) {
    model_.materials.push_back(std::move(material));
    return int(model_.materials.size()) - 1;
  }

  int add_node(tinygltf::Node node) {
    model_.nodes.push_back(std::move(node));
    return int(model_.nodes.size()) - 1;
  }

  void use_extension(const std::string& name) { model_.extensionsUsed.push_back(name); }

  std::vector<std::byte> serialize() {
    model_.buffers[0].data.resize((model_.buffers[0].data.size() + 3) & ~size_t(3), 0);
    std::ostringstream stream;
    tinygltf::TinyGLTF writer;
    if (!writer.WriteGltfSceneToStream(&model_, stream, /*prettyPrint=*/false, /*writeBinary=*/true)) {
      throw internal_error("tinygltf could not serialise the demo scene");
    }
    const std::string bytes = std::move(stream).str();
    const auto* begin = reinterpret_cast<const std::byte*>(bytes.data());
    return {begin, begin + bytes.size()};
  }

 private:
  tinygltf::Model model_;
};

tinygltf::Material textured_material(const std::string& name, int texture, double roughness) {
  tinygltf::Material m;
  m.name = name;
  m.pbrMetallicRoughness.baseColorTexture.index = texture;
  m.pbrMetallicRoughness.metallicFactor = 0.0;
  m.pbrMetallicRoughness.roughnessFactor = roughness;
  return m;
}

tinygltf::Node mesh_node(const std::string& name, int mesh, glm::vec3 translation) {
  tinygltf::Node node;
  node.name = name;
  node.mesh = mesh;
  if (translation != glm::vec3(0.0f)) node.translation = to_doubles(translation);
  return node;
}

// LINEAR keys at evenly spaced times over [0, 1], one sampler per animated property.
void add_animation(GlbBuilder& glb, const std::string& name, int node, const std::vector<glm::vec3>& translations,
                   const std::vector<glm::quat>& rotations) {
  tinygltf::Animation animation;
  animation.name = name;
  const size_t keys = translations.size();
  std::vector<float> times(keys);
  for (size_t k = 0; k < keys; ++k) times[k] = float(k) / float(keys - 1);
  const int input = glb.add_accessor(times, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, 0, {0.0}, {1.0});
  auto add_channel = [&](int output, const char* path) {
    tinygltf::AnimationSampler sampler;
    sampler.input = input;
    sampler.output = output;
    sampler.interpolation = "LINEAR";
    animation.samplers.push_back(sampler);
    tinygltf::AnimationChannel channel;
    channel.sampler = int(animation.samplers.size()) - 1;
    channel.target_node = node;
    channel.target_path = path;
    animation.channels.push_back(channel);
  };
  add_channel(glb.add_accessor(translations, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 0), "translation");
  if (!rotations.empty()) {
    // glTF stores quaternions as (x, y, z, w); glm::quat's memory order is not guaranteed to be.
    std::vector<glm::vec4> xyzw;
    for (const glm::quat& q : rotations) xyzw.push_back({q.x, q.y, q.z, q.w});
    add_channel(glb.add_accessor(xyzw, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, 0), "rotation");
  }
  glb.model().animations.push_back(animation);
}

struct ObjectSummary {
  std::string name;
  size_t triangles;
};

// An object of a scene: one node with one single-primitive mesh.
struct ObjectSpec {
  const char* name;
  MeshData mesh;
  int material;
  glm::vec3 translation;
};

// Adds each object's mesh and node to the file and the scene; returns what was added.
std::vector<ObjectSummary> add_objects(GlbBuilder& glb, std::span<const ObjectSpec> objects, tinygltf::Scene& scene) {
  std::vector<ObjectSummary> summary;
  for (const ObjectSpec& o : objects) {
    const int mesh = glb.add_mesh(o.name, o.mesh, o.material);
    scene.nodes.push_back(glb.add_node(mesh_node(o.name, mesh, o.translation)));
    summary.push_back({o.name, o.mesh.triangle_count()});
  }
  return summary;
}

// The scene's one camera (glTF camera 0, node "camera"): perspective, 4:3, 5 cm to 50 m; returns
// its node.
int add_camera(GlbBuilder& glb, double yfov, const Placement& placement) {
  tinygltf::Camera camera;
  camera.name = "camera";
  camera.type = "perspective";
  camera.perspective.yfov = yfov;
  camera.perspective.aspectRatio = 4.0 / 3.0;
  camera.perspective.znear = 0.05;
  camera.perspective.zfar = 50.0;
  glb.model().cameras.push_back(camera);
  tinygltf::Node node;
  node.name = "camera";
  node.camera = int(glb.model().cameras.size()) - 1;
  node.translation = to_doubles(placement.translation);
  node.rotation = to_doubles(placement.rotation);
  return glb.add_node(node);
}

// A point light (KHR_lights_punctual) of `watts_per_sr` radiant intensity at `position`: glTF's
// candela are divided by 683 lm/W on loading (docs/layers.md, Units). With a radius, the extras
// make it a sphere of that radius. Returns its node.
int add_point_light(GlbBuilder& glb, const std::string& name, std::vector<double> color, double watts_per_sr,
                    const glm::vec3& position, std::optional<double> sphere_radius = std::nullopt) {
  tinygltf::Light light;
  light.name = name;
  light.type = "point";
  light.color = std::move(color);
  light.intensity = watts_per_sr * 683.0;  // candela
  glb.model().lights.push_back(light);
  tinygltf::Node node;
  node.name = name;
  node.translation = to_doubles(position);
  node.extensions["KHR_lights_punctual"] =
      object_value({{"light", tinygltf::Value(int(glb.model().lights.size()) - 1)}});
  if (sphere_radius)
    node.extras = object_value({{"rayfold", object_value({{"sphere_light_radius", tinygltf::Value(*sphere_radius)}})}});
  return glb.add_node(node);
}

// The room's textured materials, with their textures (each sized to keep features legible at the
// demo's viewing distance) and samplers, added in this order: floor tiles, wallpaper, wood.
struct RoomMaterials {
  int floor, walls, wood;
};
RoomMaterials add_textured_room_materials(GlbBuilder& glb) {
  const int clamp = glb.add_sampler(TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE);
  const int wrap_around = glb.add_sampler(TINYGLTF_TEXTURE_WRAP_REPEAT);  // u closes on lathe shapes
  const int floor_tex = glb.add_texture("floor_tiles", make_floor_texture(512, {kRoomWidth, kRoomDepth}, 0.5f), clamp);
  const int wall_tex = glb.add_texture("wallpaper", make_wallpaper_texture(3072, 512, kWallLength, kWallHeight), clamp);
  const int wood_tex = glb.add_texture("wood", make_wood_texture(512), wrap_around);
  return {glb.add_material(textured_material("floor_tiles", floor_tex, 0.5)),
          glb.add_material(textured_material("wallpaper", wall_tex, 0.9)),
          glb.add_material(textured_material("wood", wood_tex, 0.6))};
}

int run(const std::filesystem::path& out_dir) {
  GlbBuilder glb;

  // Materials: diffuse-ish textured surfaces, a near-perfect mirror, clear glass and plain paint
  // on the ceiling, which only reflections and indirect light ever see.
  const auto [floor_mat, wall_mat, wood_mat] = add_textured_room_materials(glb);
  tinygltf::Material mirror;
  mirror.name = "mirror";
  mirror.pbrMetallicRoughness.baseColorFactor = {0.97, 0.96, 0.94, 1.0};
  mirror.pbrMetallicRoughness.metallicFactor = 1.0;
  mirror.pbrMetallicRoughness.roughnessFactor = 0.05;
  const int mirror_mat = glb.add_material(mirror);
  tinygltf::Material glass;
  glass.name = "glass";
  glass.pbrMetallicRoughness.metallicFactor = 0.0;
  glass.pbrMetallicRoughness.roughnessFactor = 0.0;
  glass.extensions["KHR_materials_transmission"] = object_value({{"transmissionFactor", tinygltf::Value(1.0)}});
  glass.extensions["KHR_materials_ior"] = object_value({{"ior", tinygltf::Value(1.5)}});
  const int glass_mat = glb.add_material(glass);
  tinygltf::Material paint;
  paint.name = "ceiling_paint";
  paint.pbrMetallicRoughness.baseColorFactor = {0.8, 0.79, 0.76, 1.0};
  paint.pbrMetallicRoughness.metallicFactor = 0.0;
  paint.pbrMetallicRoughness.roughnessFactor = 0.9;
  const int paint_mat = glb.add_material(paint);
  glb.use_extension("KHR_materials_transmission");
  glb.use_extension("KHR_materials_ior");

  // The objects, one node and one single-primitive mesh each.
  const ObjectSpec objects[] = {
      {"floor", make_floor(), floor_mat, glm::vec3(0.0f)},
      {"walls", make_walls(), wall_mat, glm::vec3(0.0f)},
      {"ceiling", make_ceiling(), paint_mat, glm::vec3(0.0f)},
      {"table_top", make_table_top(), wood_mat, {0.0f, kTableTop - 0.5f * kTopThickness, 0.0f}},
      {"table_stand", make_table_stand(), wood_mat, glm::vec3(0.0f)},
      {"vase", make_vase(), mirror_mat, {-0.22f, kTableTop, -0.08f}},
      {"cup", make_cup(), glass_mat, {0.20f, kTableTop, 0.12f}},
  };
  tinygltf::Scene scene;
  scene.name = "demo";
  const std::vector<ObjectSummary> summary = add_objects(glb, objects, scene);
  size_t triangles = 0;
  for (const ObjectSummary& o : summary) triangles += o.triangles;

  // The camera, at the middle of its arc.
  const int camera_index = add_camera(glb, 0.9, camera_on_arc(0.0f));
  scene.nodes.push_back(camera_index);

  // The light: a warm sphere of 5 W/sr (the demo's brightness since it was made), hanging at
  // rest on its rod.
  const int light_index =
      add_point_light(glb, "swing", {1.0, 0.92, 0.8}, 5.0, light_on_pendulum(0.0f), tidy(kSphereLightRadius));
  scene.nodes.push_back(light_index);

  glb.model().scenes.push_back(scene);
  glb.model().defaultScene = 0;

  // The same sweeps as glTF animations, for spaces whose dimensions are of kind "animation".
  std::vector<glm::vec3> camera_positions, light_positions;
  std::vector<glm::quat> camera_rotations;
  for (int k = 0; k < kAnimationKeys; ++k) {
    const float f = float(k) / float(kAnimationKeys - 1);
    const Placement p = camera_on_arc(glm::mix(kOrbitStartDeg, kOrbitEndDeg, f));
    camera_positions.push_back(p.translation);
    // Keep consecutive keys in one hemisphere so LINEAR (slerp) takes the short way round.
    glm::quat q = p.rotation;
    if (!camera_rotations.empty() && glm::dot(camera_rotations.back(), q) < 0.0f) q = -q;
    camera_rotations.push_back(q);
    light_positions.push_back(light_on_pendulum(glm::mix(-kSwingAmplitudeDeg, kSwingAmplitudeDeg, f)));
  }
  add_animation(glb, "camera_arc", camera_index, camera_positions, camera_rotations);
  add_animation(glb, "light_swing", light_index, light_positions, {});

  const std::vector<std::byte> bytes = glb.serialize();
  std::filesystem::create_directories(out_dir);
  const std::filesystem::path out = out_dir / "demo.glb";
  write_file_atomic(out, bytes);

  std::string per_object;
  for (const ObjectSummary& s : summary)
    per_object += fmt::format("{}{} {}", per_object.empty() ? "" : ", ", s.name, s.triangles);
  fmt::print("{}: {} objects, {} triangles ({}), {} bytes\n", out.string(), summary.size(), triangles, per_object,
             bytes.size());
  return 0;
}

// ---------------------------------------------------------------------------------------------
// The glass room: the demo's room and table with plain materials, a thick clear glass block, a
// frosted glass tumbler and a chrome ball on the table, lit by a small, bright emissive lamp
// hanging above them and a point light in a corner. Light reaches the table through glass and
// via the ball, and the lamp is seen in both: the case where gold frames get fireflies
// (docs/benchmarks.md, "Gold frames").

tinygltf::Material plain_material(const std::string& name, glm::vec3 colour, double roughness) {
  tinygltf::Material m;
  m.name = name;
  m.pbrMetallicRoughness.baseColorFactor = {tidy(colour.r), tidy(colour.g), tidy(colour.b), 1.0};
  m.pbrMetallicRoughness.metallicFactor = 0.0;
  m.pbrMetallicRoughness.roughnessFactor = roughness;
  return m;
}

tinygltf::Material glass_material(const std::string& name, double roughness) {
  tinygltf::Material m = plain_material(name, glm::vec3(1.0f), roughness);
  m.extensions["KHR_materials_transmission"] = object_value({{"transmissionFactor", tinygltf::Value(1.0)}});
  m.extensions["KHR_materials_ior"] = object_value({{"ior", tinygltf::Value(1.5)}});
  return m;
}

MeshData make_ball(float radius) {
  std::vector<glm::vec2> profile;
  for (int k = 0; k <= 24; ++k) {
    const float a = std::numbers::pi_v<float> * (float(k) / 24.0f - 0.5f);
    profile.push_back({radius * std::cos(a), radius * (1.0f + std::sin(a))});
  }
  profile.front().x = profile.back().x = 0.0f;
  return make_surface_of_revolution(profile, 48, 40.0f);
}

// Writes `glb` with `scene` as its default scene to `out` and says so, with its object count.
void write_scene(GlbBuilder& glb, tinygltf::Scene scene, const std::filesystem::path& out, size_t objects) {
  glb.model().scenes.push_back(std::move(scene));
  glb.model().defaultScene = 0;
  const std::vector<std::byte> bytes = glb.serialize();
  std::filesystem::create_directories(out.parent_path());
  write_file_atomic(out, bytes);
  fmt::print("{}: {} objects, {} bytes\n", out.string(), objects, bytes.size());
}

void write_glass_room(const std::filesystem::path& out_dir) {
  GlbBuilder glb;
  const int floor_mat = glb.add_material(plain_material("floor", {0.50f, 0.46f, 0.42f}, 0.6));
  const int wall_mat = glb.add_material(plain_material("walls", {0.75f, 0.74f, 0.70f}, 0.9));
  const int wood_mat = glb.add_material(plain_material("wood", {0.42f, 0.27f, 0.16f}, 0.55));
  tinygltf::Material clear = glass_material("clear_glass", 0.0);
  // A faint green body tint, as in soda-lime glass: 10 % absorbed over 10 cm.
  clear.extensions["KHR_materials_volume"] = object_value(
      {{"thicknessFactor", tinygltf::Value(0.1)},
       {"attenuationDistance", tinygltf::Value(0.1)},
       {"attenuationColor",
        tinygltf::Value(tinygltf::Value::Array{tinygltf::Value(0.9), tinygltf::Value(0.97), tinygltf::Value(0.92)})}});
  const int clear_mat = glb.add_material(clear);
  const int frosted_mat = glb.add_material(glass_material("frosted_glass", 0.3));
  tinygltf::Material chrome = plain_material("chrome", {0.95f, 0.94f, 0.92f}, 0.0);
  chrome.pbrMetallicRoughness.metallicFactor = 1.0;
  const int chrome_mat = glb.add_material(chrome);
  tinygltf::Material lamp = plain_material("lamp", glm::vec3(0.0f), 1.0);
  lamp.emissiveFactor = {1.0, 0.9, 0.75};
  lamp.extensions["KHR_materials_emissive_strength"] = object_value({{"emissiveStrength", tinygltf::Value(60.0)}});
  const int lamp_mat = glb.add_material(lamp);
  for (const char* e :
       {"KHR_materials_transmission", "KHR_materials_ior", "KHR_materials_volume", "KHR_materials_emissive_strength"})
    glb.use_extension(e);

  const ObjectSpec objects[] = {
      {"floor", make_floor(), floor_mat, glm::vec3(0.0f)},
      {"walls", make_walls(), wall_mat, glm::vec3(0.0f)},
      {"ceiling", make_ceiling(), wall_mat, glm::vec3(0.0f)},
      {"table_top", make_table_top(), wood_mat, {0.0f, kTableTop - 0.5f * kTopThickness, 0.0f}},
      {"table_stand", make_table_stand(), wood_mat, glm::vec3(0.0f)},
      {"glass_block", make_box({0.2f, 0.2f, 0.2f}, 0.05f), clear_mat, {-0.28f, kTableTop + 0.1f, -0.05f}},
      {"chrome_ball", make_ball(0.1f), chrome_mat, {0.22f, kTableTop, -0.12f}},
      {"frosted_cup", make_cup(), frosted_mat, {0.08f, kTableTop, 0.2f}},
      {"lamp", make_box({0.08f, 0.02f, 0.08f}, 0.04f), lamp_mat, {0.0f, 1.45f, -0.05f}},
  };
  tinygltf::Scene scene;
  scene.name = "glass_room";
  add_objects(glb, objects, scene);

  const glm::vec3 eye{0.0f, 1.3f, 1.7f};
  scene.nodes.push_back(add_camera(glb, 0.75, {eye, look_at(eye, {0.0f, 0.85f, 0.0f})}));

  // 2 W/sr in the front-left corner.
  scene.nodes.push_back(add_point_light(glb, "corner", {1.0, 0.97, 0.92}, 2.0, {-1.6f, 2.3f, 1.4f}));

  write_scene(glb, std::move(scene), out_dir / "glass-room.glb", std::size(objects));
}

// ---------------------------------------------------------------------------------------------
// The mirror room: the demo's room with its tiled floor and wallpaper, the table, and a tall
// convex mirror, a 100° arc of a cylinder, standing before the back wall to the left: a curved
// mirror near textured walls, whose reflection shows the room, the table and the wallpaper close
// behind it (environment maps' second scene, issue 15).

// A cylinder's outer face: radius r about +Y, `arc_deg` wide centred on +Z, from y = 0 to
// height, smooth normals pointing out; u along the arc, v down from the top.
MeshData make_curved_mirror(float radius, float arc_deg, float height, int segments, int rings) {
  MeshData mesh;
  const float arc = glm::radians(arc_deg);
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i <= segments; ++i) {
      const float a = -0.5f * arc + arc * float(i) / float(segments);
      const glm::vec3 n(std::sin(a), 0.0f, std::cos(a));
      mesh.positions.push_back(radius * n + glm::vec3(0.0f, height * float(j) / float(rings), 0.0f));
      mesh.normals.push_back(n);
      mesh.uvs.emplace_back(float(i) / float(segments), 1.0f - float(j) / float(rings));
    }
  const auto at = [&](int i, int j) { return uint32_t(j * (segments + 1) + i); };
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < segments; ++i)
      for (uint32_t v : {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i, j + 1)})
        mesh.indices.push_back(v);
  return mesh;
}

void write_mirror_room(const std::filesystem::path& out_dir) {
  GlbBuilder glb;
  const auto [floor_mat, wall_mat, wood_mat] = add_textured_room_materials(glb);
  tinygltf::Material mirror = plain_material("mirror", {0.96f, 0.96f, 0.95f}, 0.02);
  mirror.pbrMetallicRoughness.metallicFactor = 1.0;
  const int mirror_mat = glb.add_material(mirror);
  const int paint_mat = glb.add_material(plain_material("ceiling_paint", {0.8f, 0.79f, 0.76f}, 0.9));

  const ObjectSpec objects[] = {
      {"floor", make_floor(), floor_mat, glm::vec3(0.0f)},
      {"walls", make_walls(), wall_mat, glm::vec3(0.0f)},
      {"ceiling", make_ceiling(), paint_mat, glm::vec3(0.0f)},
      {"table_top", make_table_top(), wood_mat, {0.0f, kTableTop - 0.5f * kTopThickness, 0.0f}},
      {"table_stand", make_table_stand(), wood_mat, glm::vec3(0.0f)},
      // 1.4 m tall on a 0.7 m radius, its axis 0.9 m before the back wall: the arc's apex faces
      // the room, its edges come within 0.25 m of the wallpaper.
      {"mirror", make_curved_mirror(0.7f, 100.0f, 1.4f, 48, 12), mirror_mat, {-1.1f, 0.0f, -1.6f}},
  };
  tinygltf::Scene scene;
  scene.name = "mirror_room";
  add_objects(glb, objects, scene);
  // Left of the table, so the mirror shows whole with the table, the floor and the walls in it.
  const glm::vec3 eye{-1.25f, 1.3f, 1.5f};
  scene.nodes.push_back(add_camera(glb, 0.8, {eye, look_at(eye, {-0.9f, 0.75f, -1.2f})}));

  // 3 W/sr, a small sphere to the right of the table.
  scene.nodes.push_back(add_point_light(glb, "lamp", {1.0, 0.95, 0.88}, 3.0, {1.2f, 2.2f, 0.4f}, 0.06));

  write_scene(glb, std::move(scene), out_dir / "mirror-room.glb", std::size(objects));
}

}  // namespace
}  // namespace rayfold::demo

int main(int argc, char** argv) {
  try {
    if (argc != 2) throw rayfold::usage_error("usage: rayfold-make-demo OUT_DIR");
    const int status = rayfold::demo::run(argv[1]);
    rayfold::demo::write_glass_room(argv[1]);
    rayfold::demo::write_mirror_room(argv[1]);
    return status;
  } catch (const rayfold::Error& e) {
    rayfold::log::error("{}", e.what());
    return rayfold::exit_code(e.kind());
  } catch (const std::exception& e) {
    rayfold::log::error("{}", e.what());
    return rayfold::exit_code(rayfold::ErrorKind::Internal);
  }
}
