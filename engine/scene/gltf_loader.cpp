// glTF 2.0 → rayfold::Scene. tinygltf parses the file and decodes Draco and the images; this
// file turns its model into Rayfold's, validating everything it reads so that a malformed or
// unsupported file ends in one bad-input Error naming the file and the object, never a crash.
// Draco streams are checked by draco_check.cpp before tinygltf decodes them. tiny_gltf.h is
// included only here, in draco_check.cpp (for its declarations) and third_party/tinygltf_draco.cpp.

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#include <tiny_gltf.h>
#include <nlohmann/json.hpp>

#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/core/log.h"
#include "engine/scene/draco_check.h"
#include "engine/scene/scene.h"

namespace rayfold {
namespace {

namespace fs = std::filesystem;

// Luminous efficacy (lm/W) that turns KHR_lights_punctual's photometric intensities into the
// renderer's radiometric ones, as Blender's glTF importer does (docs/layers.md, Units).
constexpr double kLumensPerWatt = 683.0;

using nlohmann::json;

// tinygltf reports problems as several lines; Rayfold's messages are one line.
std::string one_line(std::string_view text) {
  std::string out;
  bool space = false;
  for (char c : text) {
    if (c == '\n' || c == '\r' || c == '\t' || c == ' ') {
      space = !out.empty();
      continue;
    }
    if (space) out += ' ';
    space = false;
    out += c;
  }
  return out;
}

// Appends ".1", ".2", … to repeated names, in order, so every name is unique and a given file
// always yields the same names.
void make_unique(std::vector<std::string*>& names) {
  std::set<std::string> taken;
  for (std::string* name : names) {
    if (taken.insert(*name).second) continue;
    for (int k = 1;; ++k) {
      std::string candidate = *name + "." + std::to_string(k);
      if (taken.insert(candidate).second) {
        *name = std::move(candidate);
        break;
      }
    }
  }
}

// --- Pre-validation ---------------------------------------------------------------------------
// tinygltf decodes KHR_draco_mesh_compression while parsing meshes, without bounds checks and
// ignoring decode failures, so draco_check decodes and verifies every Draco stream first.

// tinygltf reads external buffers through these callbacks; the files draco_check read are served
// from its copy, so tinygltf decodes exactly the bytes that were checked.
bool read_checked_file(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* files) {
  const auto& checked = *static_cast<const draco_check::Files*>(files);
  if (auto it = checked.find(path); it != checked.end()) {
    *out = it->second;
    return true;
  }
  return tinygltf::ReadWholeFile(out, err, path, nullptr);
}

// The JSON of a .gltf, or of a .glb's first chunk; nullopt when the container is broken, which
// tinygltf then reports in its own words.
std::optional<std::string_view> json_text(std::span<const std::byte> bytes, bool binary) {
  const char* data = reinterpret_cast<const char*>(bytes.data());
  if (!binary) return std::string_view(data, bytes.size());
  if (bytes.size() < 20) return std::nullopt;
  uint32_t chunk_length = 0, chunk_type = 0;
  std::memcpy(&chunk_length, data + 12, 4);
  std::memcpy(&chunk_type, data + 16, 4);
  if (chunk_type != 0x4E4F534Au || chunk_length > bytes.size() - 20) return std::nullopt;  // "JSON"
  return std::string_view(data + 20, chunk_length);
}

// --- Accessors --------------------------------------------------------------------------------

class ModelReader {
 public:
  explicit ModelReader(const tinygltf::Model& model) : model_(model) {}

  // Every element of accessor `index`, which must be of `type` (TINYGLTF_TYPE_*), as
  // count × components doubles, honouring component type, normalization, byte stride and sparse
  // substitution. Draco-decoded accessors are tightly packed in the accessor's component type,
  // whatever stride tinygltf recorded.
  std::vector<double> read(int index, int type, bool tightly_packed, std::string_view what) const {
    if (index < 0 || static_cast<size_t>(index) >= model_.accessors.size())
      throw bad_input("{}: accessor {} does not exist", what, index);
    const tinygltf::Accessor& acc = model_.accessors[static_cast<size_t>(index)];
    if (acc.type != type)
      throw bad_input("{}: accessor {} must be {}, not {}", what, index, type_name(type), type_name(acc.type));
    const int components = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(acc.type));
    if (acc.count > (size_t{1} << 31)) throw bad_input("accessor {} has an implausible count {}", index, acc.count);
    std::vector<double> out(acc.count * static_cast<size_t>(components), 0.0);
    // Without a buffer view the accessor starts as zeros (glTF 2.0 §3.6.2.3).
    if (acc.bufferView >= 0)
      read_elements(acc.bufferView, acc.byteOffset, acc.count, components, acc.componentType, acc.normalized,
                    tightly_packed, out.data(), index);
    if (acc.sparse.isSparse) apply_sparse(acc, components, out, index);
    return out;
  }

 private:
  static double component(const unsigned char* p, int type, bool normalized) {
    auto load = [p](auto v) {
      std::memcpy(&v, p, sizeof v);
      return v;
    };
    switch (type) {
      case TINYGLTF_COMPONENT_TYPE_BYTE: {
        const double v = load(int8_t{});
        return normalized ? std::max(v / 127.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
        const double v = load(uint8_t{});
        return normalized ? v / 255.0 : v;
      }
      case TINYGLTF_COMPONENT_TYPE_SHORT: {
        const double v = load(int16_t{});
        return normalized ? std::max(v / 32767.0, -1.0) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        const double v = load(uint16_t{});
        return normalized ? v / 65535.0 : v;
      }
      case TINYGLTF_COMPONENT_TYPE_INT: return load(int32_t{});
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return load(uint32_t{});
      case TINYGLTF_COMPONENT_TYPE_FLOAT: return load(float{});
      case TINYGLTF_COMPONENT_TYPE_DOUBLE: return load(double{});
    }
    return 0.0;
  }

  void read_elements(int view_index, size_t byte_offset, size_t count, int components, int component_type,
                     bool normalized, bool tightly_packed, double* out, int accessor) const {
    const int component_size = tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(component_type));
    if (component_size <= 0) throw bad_input("accessor {} has an invalid component type {}", accessor, component_type);
    if (view_index < 0 || static_cast<size_t>(view_index) >= model_.bufferViews.size())
      throw bad_input("accessor {} refers to buffer view {}, which does not exist", accessor, view_index);
    const tinygltf::BufferView& view = model_.bufferViews[static_cast<size_t>(view_index)];
    if (view.buffer < 0 || static_cast<size_t>(view.buffer) >= model_.buffers.size())
      throw bad_input("buffer view {} refers to buffer {}, which does not exist", view_index, view.buffer);
    const tinygltf::Buffer& buffer = model_.buffers[static_cast<size_t>(view.buffer)];
    const size_t element = static_cast<size_t>(components) * static_cast<size_t>(component_size);
    const size_t stride = tightly_packed || view.byteStride == 0 ? element : view.byteStride;
    if (stride < element)
      throw bad_input("buffer view {} has a byte stride smaller than accessor {}'s elements", view_index, accessor);
    if (view.byteOffset > buffer.data.size() || view.byteLength > buffer.data.size() - view.byteOffset)
      throw bad_input("buffer view {} does not fit in its buffer", view_index);
    if (count == 0) return;
    if (byte_offset > view.byteLength || (count - 1) > (view.byteLength - byte_offset) / stride ||
        byte_offset + (count - 1) * stride + element > view.byteLength)
      throw bad_input("accessor {} reads past the end of buffer view {}", accessor, view_index);
    const unsigned char* base = buffer.data.data() + view.byteOffset + byte_offset;
    for (size_t i = 0; i < count; ++i)
      for (int c = 0; c < components; ++c)
        out[i * static_cast<size_t>(components) + static_cast<size_t>(c)] =
            component(base + i * stride + static_cast<size_t>(c * component_size), component_type, normalized);
  }

  void apply_sparse(const tinygltf::Accessor& acc, int components, std::vector<double>& out, int accessor) const {
    if (acc.sparse.count < 0 || static_cast<size_t>(acc.sparse.count) > acc.count)
      throw bad_input("accessor {} has an invalid sparse count", accessor);
    const size_t count = static_cast<size_t>(acc.sparse.count);
    const int index_type = acc.sparse.indices.componentType;
    if (index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      throw bad_input("accessor {} has sparse indices of an invalid component type", accessor);
    std::vector<double> indices(count), values(count * static_cast<size_t>(components));
    read_elements(acc.sparse.indices.bufferView, static_cast<size_t>(std::max(0, acc.sparse.indices.byteOffset)), count,
                  1, index_type, false, true, indices.data(), accessor);
    read_elements(acc.sparse.values.bufferView, static_cast<size_t>(std::max(0, acc.sparse.values.byteOffset)), count,
                  components, acc.componentType, acc.normalized, true, values.data(), accessor);
    for (size_t i = 0; i < count; ++i) {
      const size_t target = static_cast<size_t>(indices[i]);
      if (target >= acc.count) throw bad_input("accessor {} has a sparse index out of range", accessor);
      std::copy_n(values.begin() + static_cast<std::ptrdiff_t>(i * static_cast<size_t>(components)), components,
                  out.begin() + static_cast<std::ptrdiff_t>(target * static_cast<size_t>(components)));
    }
  }

  static std::string type_name(int type) {
    switch (type) {
      case TINYGLTF_TYPE_SCALAR: return "SCALAR";
      case TINYGLTF_TYPE_VEC2: return "VEC2";
      case TINYGLTF_TYPE_VEC3: return "VEC3";
      case TINYGLTF_TYPE_VEC4: return "VEC4";
      case TINYGLTF_TYPE_MAT2: return "MAT2";
      case TINYGLTF_TYPE_MAT3: return "MAT3";
      case TINYGLTF_TYPE_MAT4: return "MAT4";
    }
    return "an unknown type";
  }

  const tinygltf::Model& model_;
};

// --- Conversion -------------------------------------------------------------------------------

const char* mode_name(int mode) {
  switch (mode) {
    case TINYGLTF_MODE_POINTS: return "POINTS";
    case TINYGLTF_MODE_LINE: return "LINES";
    case TINYGLTF_MODE_LINE_LOOP: return "LINE_LOOP";
    case TINYGLTF_MODE_LINE_STRIP: return "LINE_STRIP";
    case TINYGLTF_MODE_TRIANGLE_STRIP: return "TRIANGLE_STRIP";
    case TINYGLTF_MODE_TRIANGLE_FAN: return "TRIANGLE_FAN";
  }
  return "unknown";
}

const tinygltf::Value* find_value(const tinygltf::Value& object, const char* key) {
  if (!object.IsObject() || !object.Has(key)) return nullptr;
  return &object.Get(key);
}

const tinygltf::Value* find_extension(const tinygltf::ExtensionMap& extensions, const char* name) {
  auto it = extensions.find(name);
  return it == extensions.end() ? nullptr : &it->second;
}

std::optional<double> number(const tinygltf::Value* object, const char* key) {
  const tinygltf::Value* v = object ? find_value(*object, key) : nullptr;
  if (!v || !v->IsNumber()) return std::nullopt;
  return v->GetNumberAsDouble();
}

// The extensions whose absence from a reader would make it misread the file; anything else in
// extensionsRequired is refused.
const std::set<std::string> kSupportedRequired = {"KHR_draco_mesh_compression", "KHR_mesh_quantization",
                                                  "KHR_lights_punctual",        "KHR_materials_transmission",
                                                  "KHR_materials_ior",          "KHR_materials_emissive_strength",
                                                  "KHR_materials_volume"};

class Converter {
 public:
  Converter(const tinygltf::Model& model, const SceneLoadOptions& options)
      : model_(model), reader_(model), options_(options) {}

  Scene convert() {
    for (const std::string& ext : model_.extensionsRequired)
      if (!kSupportedRequired.count(ext))
        throw bad_input("the file requires glTF extension '{}', which Rayfold does not support", ext);
    convert_nodes();
    convert_materials();
    instantiate_scene_nodes();
    convert_animations();
    scene_.update_world_transforms();
    return std::move(scene_);
  }

 private:
  void convert_nodes() {
    const size_t n = model_.nodes.size();
    scene_.nodes.resize(n);
    std::vector<std::string*> names;
    for (size_t i = 0; i < n; ++i) {
      const tinygltf::Node& src = model_.nodes[i];
      Node& node = scene_.nodes[i];
      node.name = src.name.empty() ? "node" + std::to_string(i) : src.name;
      names.push_back(&node.name);
    }
    make_unique(names);
    for (size_t i = 0; i < n; ++i) {
      const tinygltf::Node& src = model_.nodes[i];
      Node& node = scene_.nodes[i];
      for (int child : src.children) {
        if (child < 0 || static_cast<size_t>(child) >= n)
          throw bad_input("child node {} does not exist", child).for_object(node.name);
        Node& c = scene_.nodes[static_cast<size_t>(child)];
        if (c.parent >= 0 || static_cast<size_t>(child) == i)
          throw bad_input("node has more than one parent (the hierarchy must be a forest)").for_object(c.name);
        c.parent = static_cast<int>(i);
        node.children.push_back(child);
      }
      if (!src.matrix.empty()) {
        if (src.matrix.size() != 16) throw bad_input("node matrix must have 16 numbers").for_object(node.name);
        glm::mat4 m;
        for (int k = 0; k < 16; ++k)
          m[k / 4][k % 4] = static_cast<float>(src.matrix[static_cast<size_t>(k)]);  // column-major
        node.matrix = m;
      } else {
        if (!src.translation.empty()) {
          if (src.translation.size() != 3)
            throw bad_input("node translation must have 3 numbers").for_object(node.name);
          node.translation = glm::vec3(src.translation[0], src.translation[1], src.translation[2]);
        }
        if (!src.rotation.empty()) {
          if (src.rotation.size() != 4) throw bad_input("node rotation must have 4 numbers").for_object(node.name);
          const glm::quat q(static_cast<float>(src.rotation[3]), static_cast<float>(src.rotation[0]),
                            static_cast<float>(src.rotation[1]), static_cast<float>(src.rotation[2]));
          if (!(glm::length(q) > 0.0f)) throw bad_input("node rotation is not a unit quaternion").for_object(node.name);
          node.rotation = glm::normalize(q);
        }
        if (!src.scale.empty()) {
          if (src.scale.size() != 3) throw bad_input("node scale must have 3 numbers").for_object(node.name);
          node.scale = glm::vec3(src.scale[0], src.scale[1], src.scale[2]);
        }
      }
    }
    // With one parent per node, a cycle is a parent chain longer than the node count.
    for (size_t i = 0; i < n; ++i) {
      int p = scene_.nodes[i].parent;
      for (size_t steps = 0; p >= 0; ++steps, p = scene_.nodes[static_cast<size_t>(p)].parent)
        if (steps > n) throw bad_input("the node hierarchy has a cycle").for_object(scene_.nodes[i].name);
    }
  }

  void convert_materials() {
    for (size_t i = 0; i < model_.materials.size(); ++i) {
      const tinygltf::Material& src = model_.materials[i];
      Material m;
      m.name = src.name.empty() ? "material" + std::to_string(i) : src.name;
      const tinygltf::PbrMetallicRoughness& pbr = src.pbrMetallicRoughness;
      if (pbr.baseColorFactor.size() == 4)
        m.base_color =
            glm::vec4(pbr.baseColorFactor[0], pbr.baseColorFactor[1], pbr.baseColorFactor[2], pbr.baseColorFactor[3]);
      m.metallic = static_cast<float>(pbr.metallicFactor);
      m.roughness = static_cast<float>(pbr.roughnessFactor);
      m.base_color_texture = texture(pbr.baseColorTexture, m.name, "base colour");
      // Emission is radiance in the renderer's units as it is, factor × emissiveStrength: no
      // photometric conversion, as Blender's importer (Emission Strength = emissiveStrength).
      float strength = 1.0f;
      if (auto s = number(find_extension(src.extensions, "KHR_materials_emissive_strength"), "emissiveStrength"))
        strength = static_cast<float>(*s);
      if (src.emissiveFactor.size() == 3)
        m.emissive = strength * glm::vec3(src.emissiveFactor[0], src.emissiveFactor[1], src.emissiveFactor[2]);
      m.emissive_texture = texture(src.emissiveTexture, m.name, "emissive");
      if (auto t = number(find_extension(src.extensions, "KHR_materials_transmission"), "transmissionFactor"))
        m.transmission = static_cast<float>(*t);
      if (auto ior = number(find_extension(src.extensions, "KHR_materials_ior"), "ior"))
        m.ior = static_cast<float>(*ior);
      if (const tinygltf::Value* volume = find_extension(src.extensions, "KHR_materials_volume")) {
        if (auto d = number(volume, "attenuationDistance")) {
          if (!(*d > 0.0))
            throw bad_input("KHR_materials_volume: attenuationDistance must be positive").for_object(m.name);
          m.attenuation_distance = static_cast<float>(*d);
        }
        if (const tinygltf::Value* color = find_value(*volume, "attenuationColor")) {
          if (!color->IsArray() || color->ArrayLen() != 3)
            throw bad_input("KHR_materials_volume: attenuationColor must have 3 numbers").for_object(m.name);
          for (int k = 0; k < 3; ++k) {
            const tinygltf::Value& c = color->Get(k);
            if (!c.IsNumber() || !(c.GetNumberAsDouble() >= 0.0 && c.GetNumberAsDouble() <= 1.0))
              throw bad_input("KHR_materials_volume: attenuationColor must be numbers in [0, 1]").for_object(m.name);
            m.attenuation_color[k] = static_cast<float>(c.GetNumberAsDouble());
          }
        }
      }
      scene_.materials.push_back(std::move(m));
    }
  }

  // Scene::textures holds only the textures materials use (they are expanded to float RGBA, so
  // unused ones are not worth the memory); returns the index there, or -1 for none.
  int texture(const tinygltf::TextureInfo& info, const std::string& material, const char* role) {
    if (info.index < 0) return -1;
    if (static_cast<size_t>(info.index) >= model_.textures.size())
      throw bad_input("{} texture {} does not exist", role, info.index).for_object(material);
    if (info.texCoord != 0)
      log::warn("material '{}': the {} texture uses TEXCOORD_{}; Rayfold maps every texture with TEXCOORD_0", material,
                role, info.texCoord);
    if (auto it = texture_index_.find(info.index); it != texture_index_.end()) return it->second;
    const tinygltf::Texture& src = model_.textures[static_cast<size_t>(info.index)];
    if (src.source < 0 || static_cast<size_t>(src.source) >= model_.images.size())
      throw bad_input("{} texture {} has no image Rayfold can read", role, info.index).for_object(material);
    const tinygltf::Image& img = model_.images[static_cast<size_t>(src.source)];
    Texture t;
    t.name = !src.name.empty() ? src.name : !img.name.empty() ? img.name : "texture" + std::to_string(info.index);
    const size_t bytes_per_channel = img.bits == 16 ? 2 : 1;
    if (img.width < 1 || img.height < 1 || (img.bits != 8 && img.bits != 16) || img.component < 1 ||
        img.component > 4 ||
        img.image.size() != static_cast<size_t>(img.width) * static_cast<size_t>(img.height) *
                                static_cast<size_t>(img.component) * bytes_per_channel)
      throw bad_input("{} texture '{}' could not be decoded", role, t.name).for_object(material);
    // Stored values scaled to 0..1, still sRGB-encoded (Texture::srgb says so); missing channels
    // follow the usual expansion: grey → RGB, alpha → 1.
    t.image = Image(img.width, img.height);
    const double scale = img.bits == 16 ? 1.0 / 65535.0 : 1.0 / 255.0;
    const size_t c = static_cast<size_t>(img.component);
    std::span<glm::vec4> px = t.image.pixels();
    for (size_t p = 0; p < px.size(); ++p) {
      float v[4];
      for (size_t k = 0; k < c; ++k) {
        const size_t at = (p * c + k) * bytes_per_channel;
        const double raw =
            bytes_per_channel == 2 ? double(uint16_t(img.image[at] | (img.image[at + 1] << 8))) : double(img.image[at]);
        v[k] = static_cast<float>(raw * scale);
      }
      if (c <= 2) px[p] = glm::vec4(v[0], v[0], v[0], c == 2 ? v[1] : 1.0f);
      else px[p] = glm::vec4(v[0], v[1], v[2], c == 4 ? v[3] : 1.0f);
    }
    t.srgb = true;  // Rayfold reads base-colour and emissive textures, both sRGB per glTF
    scene_.textures.push_back(std::move(t));
    const int index = static_cast<int>(scene_.textures.size()) - 1;
    texture_index_[info.index] = index;
    return index;
  }

  // Objects, lights and cameras come from the nodes of the active scene and their descendants.
  void instantiate_scene_nodes() {
    std::vector<int> roots;
    if (!model_.scenes.empty()) {
      const int s = model_.defaultScene >= 0 ? model_.defaultScene : 0;
      if (static_cast<size_t>(s) >= model_.scenes.size()) throw bad_input("default scene {} does not exist", s);
      roots = model_.scenes[static_cast<size_t>(s)].nodes;
    } else {
      for (size_t i = 0; i < scene_.nodes.size(); ++i)
        if (scene_.nodes[i].parent < 0) roots.push_back(static_cast<int>(i));
    }
    std::vector<bool> active(scene_.nodes.size(), false);
    std::vector<int> stack;
    for (int r : roots) {
      if (r < 0 || static_cast<size_t>(r) >= scene_.nodes.size())
        throw bad_input("scene root node {} does not exist", r);
      stack.push_back(r);
    }
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      if (active[static_cast<size_t>(i)]) continue;
      active[static_cast<size_t>(i)] = true;
      for (int c : scene_.nodes[static_cast<size_t>(i)].children) stack.push_back(c);
    }
    // Node order, not traversal order, so objects are listed as the file lists their nodes.
    for (size_t i = 0; i < scene_.nodes.size(); ++i) {
      if (!active[i]) continue;
      const tinygltf::Node& src = model_.nodes[i];
      const std::string& name = scene_.nodes[i].name;
      if (src.mesh >= 0) add_objects(static_cast<int>(i), src);
      if (src.camera >= 0) add_camera(static_cast<int>(i), src.camera);
      if (const tinygltf::Value* ext = find_extension(src.extensions, "KHR_lights_punctual"))
        add_light(static_cast<int>(i), *ext, src);
      if (src.skin >= 0) log::warn("node '{}': skinning is ignored", name);
    }
    std::vector<std::string*> names;
    for (Object& o : scene_.objects) names.push_back(&o.name);
    make_unique(names);
  }

  void add_objects(int node, const tinygltf::Node& src) {
    const std::string& node_name = scene_.nodes[static_cast<size_t>(node)].name;
    if (static_cast<size_t>(src.mesh) >= model_.meshes.size())
      throw bad_input("mesh {} does not exist", src.mesh).for_object(node_name);
    const tinygltf::Mesh& mesh = model_.meshes[static_cast<size_t>(src.mesh)];
    for (size_t k = 0; k < mesh.primitives.size(); ++k) {
      Object object;
      object.name = mesh.primitives.size() == 1 ? node_name : node_name + "." + std::to_string(k);
      object.node = node;
      const tinygltf::Primitive& prim = mesh.primitives[k];
      if (prim.material >= 0 && static_cast<size_t>(prim.material) >= scene_.materials.size())
        throw bad_input("material {} does not exist", prim.material).for_object(object.name);
      object.material = prim.material;
      // A mesh used by several nodes is converted once.
      const auto key = std::make_pair(src.mesh, k);
      auto it = mesh_cache_.find(key);
      if (it == mesh_cache_.end()) {
        try {
          it = mesh_cache_.emplace(key, convert_primitive(prim)).first;
        } catch (Error& e) {
          throw e.for_object(object.name);
        }
      }
      object.mesh = it->second;
      if (!prim.targets.empty()) log::warn("object '{}': morph targets are ignored", object.name);
      scene_.objects.push_back(std::move(object));
    }
  }

  Mesh convert_primitive(const tinygltf::Primitive& prim) {
    if (prim.mode != TINYGLTF_MODE_TRIANGLES)
      throw bad_input("primitive mode {} ({}) is not supported; Rayfold reads TRIANGLES only", prim.mode,
                      mode_name(prim.mode));
    // The accessors tinygltf filled from Draco data, which it packs tightly (see ModelReader::read).
    std::set<int> draco_accessors;
    if (const tinygltf::Value* draco = find_extension(prim.extensions, "KHR_draco_mesh_compression")) {
      if (prim.indices < 0) throw bad_input("KHR_draco_mesh_compression: the primitive has no indices");
      draco_accessors.insert(prim.indices);
      if (const tinygltf::Value* attributes = find_value(*draco, "attributes"))
        for (const std::string& key : attributes->Keys())
          if (auto a = prim.attributes.find(key); a != prim.attributes.end()) draco_accessors.insert(a->second);
      for (int a : draco_accessors)
        if (model_.accessors[static_cast<size_t>(a)].bufferView < 0)
          throw bad_input("KHR_draco_mesh_compression: the Draco data could not be decoded");
    }
    auto attribute = [&](const char* semantic, int type) -> std::optional<std::vector<double>> {
      auto it = prim.attributes.find(semantic);
      if (it == prim.attributes.end()) return std::nullopt;
      std::vector<double> v = reader_.read(it->second, type, draco_accessors.count(it->second) > 0, semantic);
      for (double x : v)
        if (!std::isfinite(x)) throw bad_input("{} has a value that is not finite", semantic);
      return v;
    };

    Mesh mesh;
    const auto positions = attribute("POSITION", TINYGLTF_TYPE_VEC3);
    if (!positions) throw bad_input("mesh has no POSITION attribute");
    const size_t n = positions->size() / 3;
    mesh.positions.resize(n);
    for (size_t i = 0; i < n; ++i)
      mesh.positions[i] = glm::vec3((*positions)[3 * i], (*positions)[3 * i + 1], (*positions)[3 * i + 2]);

    if (const auto uvs = attribute("TEXCOORD_0", TINYGLTF_TYPE_VEC2)) {
      if (uvs->size() / 2 != n) throw bad_input("TEXCOORD_0 has {} entries for {} vertices", uvs->size() / 2, n);
      mesh.uvs.resize(n);
      for (size_t i = 0; i < n; ++i) mesh.uvs[i] = glm::vec2((*uvs)[2 * i], (*uvs)[2 * i + 1]);
    } else if (options_.require_texcoords) {
      throw bad_input(
          "mesh has no TEXCOORD_0, which Rayfold needs as the object's texture domain "
          "(unwrap it in the modelling tool and export UVs)");
    }

    if (prim.indices >= 0) {
      const std::vector<double> indices =
          reader_.read(prim.indices, TINYGLTF_TYPE_SCALAR, draco_accessors.count(prim.indices) > 0, "indices");
      const int type = model_.accessors[static_cast<size_t>(prim.indices)].componentType;
      if (type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
          type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
        throw bad_input("indices must be unsigned byte, short or int scalars");
      mesh.indices.reserve(indices.size());
      for (double i : indices) {
        if (i >= static_cast<double>(n)) throw bad_input("index {} is out of range ({} vertices)", i, n);
        mesh.indices.push_back(static_cast<uint32_t>(i));
      }
    } else {
      mesh.indices.resize(n);
      for (size_t i = 0; i < n; ++i) mesh.indices[i] = static_cast<uint32_t>(i);
    }
    if (mesh.indices.size() % 3 != 0)
      throw bad_input("a triangle list needs a multiple of 3 indices, not {}", mesh.indices.size());

    if (const auto normals = attribute("NORMAL", TINYGLTF_TYPE_VEC3)) {
      if (normals->size() / 3 != n) throw bad_input("NORMAL has {} entries for {} vertices", normals->size() / 3, n);
      mesh.normals.resize(n);
      for (size_t i = 0; i < n; ++i) {
        const glm::vec3 v((*normals)[3 * i], (*normals)[3 * i + 1], (*normals)[3 * i + 2]);
        const float length = glm::length(v);
        // Quantized normals are only nearly unit; a zero normal has no direction to keep.
        mesh.normals[i] = length > 0.0f ? v / length : glm::vec3(0.0f, 0.0f, 1.0f);
      }
    } else {
      flat_normals(mesh);
    }
    return mesh;
  }

  // glTF: "When normals are not specified, client implementations MUST calculate flat normals",
  // which needs each triangle to own its corners.
  static void flat_normals(Mesh& mesh) {
    Mesh flat;
    const size_t corners = mesh.indices.size();
    flat.positions.resize(corners);
    flat.normals.resize(corners);
    if (!mesh.uvs.empty()) flat.uvs.resize(corners);
    flat.indices.resize(corners);
    for (size_t t = 0; t < corners; t += 3) {
      const glm::vec3 p0 = mesh.positions[mesh.indices[t]], p1 = mesh.positions[mesh.indices[t + 1]],
                      p2 = mesh.positions[mesh.indices[t + 2]];
      const glm::vec3 c = glm::cross(p1 - p0, p2 - p0);
      const float length = glm::length(c);
      const glm::vec3 normal = length > 0.0f ? c / length : glm::vec3(0.0f, 0.0f, 1.0f);  // degenerate: any
      for (size_t k = 0; k < 3; ++k) {
        flat.positions[t + k] = mesh.positions[mesh.indices[t + k]];
        flat.normals[t + k] = normal;
        if (!mesh.uvs.empty()) flat.uvs[t + k] = mesh.uvs[mesh.indices[t + k]];
        flat.indices[t + k] = static_cast<uint32_t>(t + k);
      }
    }
    mesh = std::move(flat);
  }

  void add_camera(int node, int index) {
    const std::string& name = scene_.nodes[static_cast<size_t>(node)].name;
    if (static_cast<size_t>(index) >= model_.cameras.size())
      throw bad_input("camera {} does not exist", index).for_object(name);
    const tinygltf::Camera& src = model_.cameras[static_cast<size_t>(index)];
    if (src.type != "perspective")
      throw bad_input("camera type '{}' is not supported; Rayfold renders perspective cameras only", src.type)
          .for_object(name);
    const tinygltf::PerspectiveCamera& p = src.perspective;
    if (!(p.yfov > 0.0 && p.yfov < 3.14159) || !(p.znear > 0.0) || p.zfar < 0.0 ||
        (p.zfar > 0.0 && p.zfar <= p.znear) || p.aspectRatio < 0.0)
      throw bad_input("camera has an invalid perspective (yfov {}, znear {}, zfar {}, aspectRatio {})", p.yfov, p.znear,
                      p.zfar, p.aspectRatio)
          .for_object(name);
    Camera camera;
    camera.name = name;  // the node's name: a camera is identified by where it is placed
    camera.node = node;
    camera.yfov = static_cast<float>(p.yfov);
    camera.aspect_ratio = static_cast<float>(p.aspectRatio);
    camera.znear = static_cast<float>(p.znear);
    camera.zfar = static_cast<float>(p.zfar);
    scene_.cameras.push_back(camera);
  }

  void add_light(int node, const tinygltf::Value& ext, const tinygltf::Node& src) {
    const std::string& name = scene_.nodes[static_cast<size_t>(node)].name;
    const tinygltf::Value* index = find_value(ext, "light");
    if (!index || !index->IsInt() || index->GetNumberAsInt() < 0 ||
        static_cast<size_t>(index->GetNumberAsInt()) >= model_.lights.size())
      throw bad_input("KHR_lights_punctual: the node's light index is missing or out of range").for_object(name);
    const tinygltf::Light& l = model_.lights[static_cast<size_t>(index->GetNumberAsInt())];
    Light light;
    light.name = name;  // the node's name, like objects and cameras
    light.node = node;
    if (l.type == "point") light.type = LightType::Point;
    else if (l.type == "spot") light.type = LightType::Spot;
    else if (l.type == "directional") light.type = LightType::Directional;
    else throw bad_input("KHR_lights_punctual: unknown light type '{}'", l.type).for_object(name);
    if (l.color.size() == 3) light.color = glm::vec3(l.color[0], l.color[1], l.color[2]);
    light.range = static_cast<float>(l.range);
    light.inner_cone = static_cast<float>(l.spot.innerConeAngle);
    light.outer_cone = static_cast<float>(l.spot.outerConeAngle);
    if (l.intensity < 0.0 || light.range < 0.0f)
      throw bad_input("KHR_lights_punctual: negative intensity or range").for_object(name);
    // glTF's photometric intensity (candela for point and spot, lux for directional) in the
    // renderer's radiometric units, as Blender's glTF importer converts it (docs/layers.md, Units):
    // the importer gives a point or spot light 4π·cd/683 W, which Cycles emits as 1/(4π) of that
    // per steradian, and a sun lux/683 W/m².
    light.intensity = static_cast<float>(l.intensity / kLumensPerWatt);
    // The sphere radius sits in the node's extras (where the sample puts it), or the light's.
    for (const tinygltf::Value* extras : {&src.extras, &l.extras}) {
      const tinygltf::Value* rayfold = find_value(*extras, "rayfold");
      const tinygltf::Value* radius = rayfold ? find_value(*rayfold, "sphere_light_radius") : nullptr;
      if (!radius) continue;
      if (!radius->IsNumber() || !(radius->GetNumberAsDouble() >= 0.0) || !std::isfinite(radius->GetNumberAsDouble()))
        throw bad_input("extras.rayfold.sphere_light_radius must be a number >= 0").for_object(name);
      if (light.type == LightType::Directional)
        throw bad_input("extras.rayfold.sphere_light_radius cannot apply to a directional light").for_object(name);
      light.sphere_radius = static_cast<float>(radius->GetNumberAsDouble());
      break;
    }
    scene_.lights.push_back(light);
  }

  void convert_animations() {
    std::vector<std::string*> names;
    for (size_t a = 0; a < model_.animations.size(); ++a) {
      const tinygltf::Animation& src = model_.animations[a];
      Animation anim;
      anim.name = src.name.empty() ? "animation" + std::to_string(a) : src.name;
      bool first = true;
      for (const tinygltf::AnimationChannel& ch : src.channels) {
        if (ch.target_path == "weights") {
          log::warn("animation '{}': a morph-target weights channel is ignored", anim.name);
          continue;
        }
        AnimationChannel channel;
        if (ch.target_path == "translation") channel.path = AnimatedPath::Translation;
        else if (ch.target_path == "rotation") channel.path = AnimatedPath::Rotation;
        else if (ch.target_path == "scale") channel.path = AnimatedPath::Scale;
        else throw bad_input("animation channel path '{}' is not supported", ch.target_path).for_object(anim.name);
        if (ch.target_node < 0 || static_cast<size_t>(ch.target_node) >= scene_.nodes.size())
          throw bad_input("animation channel targets node {}, which does not exist", ch.target_node)
              .for_object(anim.name);
        if (scene_.nodes[static_cast<size_t>(ch.target_node)].matrix)
          throw bad_input("animation targets node '{}', whose transform is a matrix (glTF allows TRS only)",
                          scene_.nodes[static_cast<size_t>(ch.target_node)].name)
              .for_object(anim.name);
        channel.node = ch.target_node;
        if (ch.sampler < 0 || static_cast<size_t>(ch.sampler) >= src.samplers.size())
          throw bad_input("animation sampler {} does not exist", ch.sampler).for_object(anim.name);
        const tinygltf::AnimationSampler& sampler = src.samplers[static_cast<size_t>(ch.sampler)];
        if (sampler.interpolation == "STEP") channel.interpolation = Interpolation::Step;
        else if (sampler.interpolation == "LINEAR") channel.interpolation = Interpolation::Linear;
        else if (sampler.interpolation == "CUBICSPLINE") channel.interpolation = Interpolation::CubicSpline;
        else throw bad_input("unknown animation interpolation '{}'", sampler.interpolation).for_object(anim.name);
        try {
          read_keys(sampler, channel);
        } catch (Error& e) {
          throw e.for_object(anim.name);
        }
        anim.start_time = first ? channel.times.front() : std::min(anim.start_time, channel.times.front());
        anim.end_time = first ? channel.times.back() : std::max(anim.end_time, channel.times.back());
        first = false;
        anim.channels.push_back(std::move(channel));
      }
      scene_.animations.push_back(std::move(anim));
    }
    for (Animation& a : scene_.animations) names.push_back(&a.name);
    make_unique(names);
  }

  void read_keys(const tinygltf::AnimationSampler& sampler, AnimationChannel& channel) const {
    const std::vector<double> times = reader_.read(sampler.input, TINYGLTF_TYPE_SCALAR, false, "animation input");
    if (times.empty()) throw bad_input("animation input must be a non-empty list of times");
    for (size_t i = 0; i < times.size(); ++i) {
      if (!std::isfinite(times[i]) || (i > 0 && !(times[i] > times[i - 1])))
        throw bad_input("animation key times must be finite and strictly increasing");
      channel.times.push_back(static_cast<float>(times[i]));
    }
    const bool rotation = channel.path == AnimatedPath::Rotation;
    const size_t want = rotation ? 4 : 3;
    const std::vector<double> values =
        reader_.read(sampler.output, rotation ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3, false, "animation output");
    const size_t per_key = channel.interpolation == Interpolation::CubicSpline ? 3 : 1;
    if (values.size() != times.size() * per_key * want)
      throw bad_input("animation output needs {} {}-component values for {} keys", times.size() * per_key, want,
                      times.size());
    for (size_t i = 0; i < values.size(); i += want) {
      glm::vec4 v(values[i], values[i + 1], values[i + 2], want == 4 ? values[i + 3] : 0.0);
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z) || !std::isfinite(v.w))
        throw bad_input("animation output has a value that is not finite");
      channel.values.push_back(v);
    }
  }

  const tinygltf::Model& model_;
  ModelReader reader_;
  const SceneLoadOptions& options_;
  Scene scene_;
  std::map<int, int> texture_index_;                   // glTF texture → Scene::textures
  std::map<std::pair<int, size_t>, Mesh> mesh_cache_;  // (mesh, primitive) → converted
};

}  // namespace

Scene load_gltf(const std::string& path, const SceneLoadOptions& options) {
  try {
    return load_gltf_bytes(read_file(path), fs::path(path).parent_path().string(), options);
  } catch (Error& e) {
    throw e.in_file(path);
  }
}

Scene load_gltf_bytes(std::span<const std::byte> bytes, const std::string& base_dir, const SceneLoadOptions& options) {
  {
    // The container is told by its magic number, not by the file name.
    const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
    bool draco = false;
    draco_check::Files checked_files;
    // Also refuses a BIN chunk that overruns the file, which tinygltf would read past the end of.
    const std::span<const std::byte> bin = binary ? draco_check::glb_bin_chunk(bytes) : std::span<const std::byte>();
    if (const auto text = json_text(bytes, binary)) {
      json doc;
      try {
        doc = json::parse(*text);
      } catch (const json::exception& e) {
        std::string what = e.what();
        // nlohmann prefixes "[json.exception.parse_error.101] "; the rest says where and why.
        if (auto close = what.find("] "); what.starts_with("[json.") && close != std::string::npos)
          what.erase(0, close + 2);
        throw bad_input("not valid glTF JSON: {}", one_line(what));
      }
      if (!doc.is_object()) throw bad_input("not valid glTF: the JSON document is not an object");
      draco = draco_check::check({.doc = doc, .binary = binary, .bin = bin, .base_dir = base_dir}, checked_files);
    }

    tinygltf::TinyGLTF gltf;
    gltf.SetFsCallbacks({&tinygltf::FileExists, &tinygltf::ExpandFilePath, &read_checked_file,
                         &tinygltf::WriteWholeFile, &checked_files});
    tinygltf::Model model;
    std::string err, warn;
    const bool ok =
        binary ? gltf.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()),
                                           static_cast<unsigned int>(bytes.size()), base_dir)
               : gltf.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()),
                                          static_cast<unsigned int>(bytes.size()), base_dir);
    if (!ok) {
      // tinygltf ignores a failed Draco decode and then finds the accessors it should have filled
      // without data; say what most likely happened.
      const bool undecoded = draco && err.find("bufferView") != std::string::npos;
      throw bad_input("cannot load glTF: {}{}", one_line(err.empty() ? "unknown tinygltf error" : err),
                      undecoded ? " (the Draco data could not be decoded)" : "");
    }
    // tinygltf also records recoverable problems in err while succeeding; they are warnings.
    if (!err.empty()) log::warn("glTF: {}", one_line(err));
    if (!warn.empty()) log::warn("glTF: {}", one_line(warn));
    return Converter(model, options).convert();
  }
}

}  // namespace rayfold
