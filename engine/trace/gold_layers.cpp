#include "engine/trace/gold_layers.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <nlohmann/json.hpp>

#include "engine/core/error.h"
#include "engine/core/hash.h"
#include "engine/image/exr.h"

namespace rayfold {
namespace {

// Version 1 files have no reflection layers; version 2 is written only when some object has them,
// so a scene without reflectors keeps writing files every version-1 reader takes.
constexpr int kVersionPlain = 1;
constexpr int kVersionReflections = 2;
constexpr std::string_view kAttributePrefix = "rayfold/";
constexpr const char* kVersionAttribute = "rayfold/layers_version";
constexpr const char* kObjectsAttribute = "rayfold/objects";
constexpr const char* kReflectorsAttribute = "rayfold/reflectors";
constexpr const char* kSplitAttribute = "rayfold/reflection_split";
constexpr const char* kChecksumAttribute = "rayfold/checksum";
constexpr std::string_view kSplitLocal = "local+distant", kSplitDistant = "distant";

bool reserved(const std::string& name) {
  return name == kVersionAttribute || name == kObjectsAttribute || name == kReflectorsAttribute ||
         name == kSplitAttribute || name == kChecksumAttribute;
}

// XXH3 over every channel's name and bits in name order, so the checksum does not depend on
// the order in which a writer or reader lists channels.
std::string channel_checksum(const ExrPart& part) {
  std::vector<const ExrChannel*> sorted;
  for (const ExrChannel& c : part.channels) sorted.push_back(&c);
  std::sort(sorted.begin(), sorted.end(), [](const ExrChannel* a, const ExrChannel* b) { return a->name < b->name; });
  Hasher hasher;
  hasher.add(static_cast<int64_t>(part.width)).add(static_cast<int64_t>(part.height));
  for (const ExrChannel* c : sorted) hasher.add(c->name).add(std::as_bytes(std::span(c->pixels)));
  return hasher.finish().hex();
}

void check_layer(const Image& image, const GoldLayers& layers, const std::string& what) {
  if (image.width() != layers.width || image.height() != layers.height)
    throw internal_error("gold layer '{}' is {}x{}, but the layers are {}x{}", what, image.width(), image.height(),
                         layers.width, layers.height);
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) {
      const glm::vec4& p = image.at(x, y);
      if (!std::isfinite(p.r) || !std::isfinite(p.g) || !std::isfinite(p.b) || !std::isfinite(p.a))
        throw internal_error("gold layer '{}' has a non-finite value at pixel ({}, {})", what, x, y);
    }
}

}  // namespace

const ObjectLayers* GoldLayers::find(const std::string& object) const {
  for (const ObjectLayers& o : objects)
    if (o.name == object) return &o;
  return nullptr;
}

const ReflectionLayers* GoldLayers::find_reflection(const std::string& object) const {
  for (const ReflectionLayers& r : reflections)
    if (r.object == object) return &r;
  return nullptr;
}

void write_gold_layers(const std::filesystem::path& path, const GoldLayers& layers) {
  // Our own renderer and importer build these, so a malformed value is a bug, not bad input.
  if (layers.width < 1 || layers.height < 1)
    throw internal_error("gold layers must have a positive size, not {}x{}", layers.width, layers.height);
  std::set<std::string> names;
  nlohmann::json object_names = nlohmann::json::array(), reflector_names = nlohmann::json::array();
  for (const ObjectLayers& o : layers.objects) {
    if (o.name.empty()) throw internal_error("gold layers: an object has no name");
    if (!names.insert(o.name).second) throw internal_error("gold layers: object '{}' appears twice", o.name);
    object_names.push_back(o.name);
  }
  std::set<std::string> reflectors;
  size_t with_local = 0;
  for (const ReflectionLayers& r : layers.reflections) {
    if (!names.contains(r.object) || !reflectors.insert(r.object).second)
      throw internal_error("gold layers: reflector '{}' is not an object or appears twice", r.object);
    reflector_names.push_back(r.object);
    with_local += !r.local.empty();
  }
  if (with_local != 0 && with_local != layers.reflections.size())
    throw internal_error("gold layers: either every reflector has a local layer or none has");

  ExrFile file;
  ExrPart& part = file.parts.emplace_back();
  part.width = layers.width;
  part.height = layers.height;
  check_layer(layers.combined, layers, "combined");
  check_layer(layers.background, layers, "background");
  part.add_layer("combined", layers.combined, "RGBA");
  part.add_layer("background", layers.background, "RGB");
  for (const ObjectLayers& o : layers.objects) {
    check_layer(o.coverage, layers, o.name + ".coverage");
    check_layer(o.diffuse, layers, o.name + ".diffuse");
    check_layer(o.specular, layers, o.name + ".specular");
    part.add_layer(o.name + ".coverage", o.coverage, "Y");
    part.add_layer(o.name + ".diffuse", o.diffuse, "RGB");
    part.add_layer(o.name + ".specular", o.specular, "RGB");
  }
  for (const ReflectionLayers& r : layers.reflections) {
    check_layer(r.fresnel, layers, r.object + ".fresnel");
    check_layer(r.distant, layers, r.object + ".distant");
    part.add_layer(r.object + ".fresnel", r.fresnel, "RGB");
    if (with_local) {
      check_layer(r.local, layers, r.object + ".local");
      part.add_layer(r.object + ".local", r.local, "RGBA");
    }
    part.add_layer(r.object + ".distant", r.distant, "RGB");
  }

  for (const auto& [key, value] : layers.attributes) {
    const std::string name = std::string(kAttributePrefix) + key;
    if (key.empty() || reserved(name)) throw internal_error("gold layers cannot carry an attribute named '{}'", key);
    part.string_attributes[name] = value;
  }
  const bool reflections = !reflector_names.empty();
  part.string_attributes[kVersionAttribute] = std::to_string(reflections ? kVersionReflections : kVersionPlain);
  part.string_attributes[kObjectsAttribute] = object_names.dump();
  if (reflections) {
    part.string_attributes[kReflectorsAttribute] = reflector_names.dump();
    part.string_attributes[kSplitAttribute] = std::string(with_local ? kSplitLocal : kSplitDistant);
  }
  part.string_attributes[kChecksumAttribute] = channel_checksum(part);
  write_exr(path, file);
}

GoldLayers read_gold_layers(const std::filesystem::path& path) {
  try {
    const ExrFile file = read_exr(path);
    if (file.parts.size() != 1)
      throw bad_input("gold layers must be a single-part EXR, not {} parts", file.parts.size());
    const ExrPart& part = file.parts[0];
    const auto attribute = [&](const char* name) -> const std::string* {
      const auto it = part.string_attributes.find(name);
      return it == part.string_attributes.end() ? nullptr : &it->second;
    };

    const std::string* version = attribute(kVersionAttribute);
    if (!version) throw bad_input("not a gold-layers file: no '{}' attribute", kVersionAttribute);
    if (*version != std::to_string(kVersionPlain) && *version != std::to_string(kVersionReflections))
      throw bad_input("unsupported gold-layers version '{}' (this reader knows versions {} and {})", *version,
                      kVersionPlain, kVersionReflections);
    const bool reflections = *version == std::to_string(kVersionReflections);

    const std::string* objects_text = attribute(kObjectsAttribute);
    if (!objects_text) throw bad_input("gold layers have no '{}' attribute", kObjectsAttribute);
    const nlohmann::json objects = nlohmann::json::parse(*objects_text, nullptr, /*allow_exceptions=*/false);
    if (!objects.is_array()) throw bad_input("gold layers: '{}' must be a JSON array of names", kObjectsAttribute);

    GoldLayers layers;
    layers.width = part.width;
    layers.height = part.height;
    if (layers.width < 1 || layers.height < 1) throw bad_input("gold layers have size {}x{}", part.width, part.height);

    // Every channel must be one the layout names, so a stray layer cannot hide an object list
    // that lost a name.
    std::set<std::string> expected;
    const auto take = [&](const std::string& prefix, std::string_view letters) {
      for (char letter : letters) {
        const std::string channel = prefix + "." + letter;
        if (!part.find_channel(channel)) throw bad_input("gold layers have no channel '{}'", channel);
        expected.insert(channel);
      }
      return part.layer_rgba(prefix, letters);
    };
    layers.combined = take("combined", "RGBA");
    layers.background = take("background", "RGB");
    // Version 2: the reflectors, each a listed object, and whether they have local layers.
    std::set<std::string> reflectors;
    bool local_split = false;
    if (reflections) {
      const std::string* list = attribute(kReflectorsAttribute);
      const std::string* split = attribute(kSplitAttribute);
      if (!list) throw bad_input("gold layers version 2 have no '{}' attribute", kReflectorsAttribute);
      if (!split || (*split != kSplitLocal && *split != kSplitDistant))
        throw bad_input("gold layers version 2 need '{}' to be '{}' or '{}'", kSplitAttribute, kSplitLocal,
                        kSplitDistant);
      local_split = *split == kSplitLocal;
      const nlohmann::json names = nlohmann::json::parse(*list, nullptr, /*allow_exceptions=*/false);
      if (!names.is_array() || names.empty())
        throw bad_input("gold layers: '{}' must be a non-empty JSON array of names", kReflectorsAttribute);
      for (const nlohmann::json& name : names) {
        if (!name.is_string())
          throw bad_input("gold layers: '{}' must list names, not {}", kReflectorsAttribute, name.dump());
        if (!reflectors.insert(name.get<std::string>()).second)
          throw bad_input("gold layers list reflector '{}' twice", name.get<std::string>());
      }
    } else if (attribute(kReflectorsAttribute) || attribute(kSplitAttribute)) {
      throw bad_input("gold layers version 1 cannot have reflection layers");
    }
    std::set<std::string> seen;
    for (const nlohmann::json& name : objects) {
      if (!name.is_string() || name.get<std::string>().empty())
        throw bad_input("gold layers: '{}' must list non-empty names, not {}", kObjectsAttribute, name.dump());
      const std::string object = name.get<std::string>();
      if (!seen.insert(object).second) throw bad_input("gold layers list object '{}' twice", object);
      layers.objects.push_back(ObjectLayers{.name = object,
                                            .coverage = take(object + ".coverage", "Y"),
                                            .diffuse = take(object + ".diffuse", "RGB"),
                                            .specular = take(object + ".specular", "RGB")});
      if (reflectors.contains(object)) {
        ReflectionLayers& r = layers.reflections.emplace_back();
        r.object = object;
        r.fresnel = take(object + ".fresnel", "RGB");
        if (local_split) r.local = take(object + ".local", "RGBA");
        r.distant = take(object + ".distant", "RGB");
      }
    }
    for (const std::string& reflector : reflectors)
      if (!seen.contains(reflector))
        throw bad_input("gold layers list reflector '{}', which is no listed object", reflector);
    for (const ExrChannel& c : part.channels)
      if (!expected.contains(c.name))
        throw bad_input("gold layers have channel '{}', which belongs to no listed layer", c.name);

    const std::string* checksum = attribute(kChecksumAttribute);
    if (!checksum) throw bad_input("gold layers have no '{}' attribute", kChecksumAttribute);
    if (*checksum != channel_checksum(part))
      throw bad_input("gold layers fail their checksum: the pixel data is corrupt");

    for (const auto& [name, value] : part.string_attributes) {
      if (!name.starts_with(kAttributePrefix) || reserved(name)) continue;
      layers.attributes.emplace(name.substr(kAttributePrefix.size()), value);
    }
    return layers;
  } catch (Error& e) {
    throw e.in_file(path.string());
  }
}

}  // namespace rayfold
