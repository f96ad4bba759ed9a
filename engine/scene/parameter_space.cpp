#include "engine/scene/parameter_space.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <set>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "engine/core/error.h"
#include "engine/core/file_io.h"

namespace rayfold {
namespace {

using nlohmann::json;

constexpr int kVersion = 1;
// Limits that catch typos before they become absurd allocations downstream.
constexpr int64_t kMaxImageSide = 32768;
constexpr int64_t kMaxSupersampling = 16;
constexpr int64_t kMaxSamplesPerPixel = int64_t{1} << 20;
constexpr size_t kMaxSampleCount = size_t{1} << 31;

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// A JSON value for an error message, shortened so the message stays one readable line.
std::string shown(const json& v) {
  std::string s = v.dump();
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}

// Reads the fields of one JSON object, with errors that name the file, the context (which
// dimension) and the field, and rejects keys it was not told about (typos, mostly).
class Fields {
 public:
  Fields(const json& object, std::string context, std::string prefix, const std::string& source)
      : object_(object), context_(std::move(context)), prefix_(std::move(prefix)), source_(source) {}

  Error fail(std::string_view message) const {
    return bad_input("{}{}", context_.empty() ? "" : context_ + ": ", message).in_file(source_);
  }
  std::string field(std::string_view key) const { return "field '" + prefix_ + std::string(key) + "'"; }

  void allow_only(const std::vector<std::string>& keys, std::string_view what = "") const {
    for (const auto& [key, value] : object_.items())
      if (std::find(keys.begin(), keys.end(), key) == keys.end())
        throw fail(fmt::format("unknown field '{}{}'{} (expected {})", prefix_, key, what, join(keys)));
  }

  bool has(const char* key) const { return object_.contains(key); }
  const json& get(const char* key) const {
    if (!object_.contains(key)) throw fail(fmt::format("missing required {}", field(key)));
    return object_.at(key);
  }

  int64_t integer(const char* key, int64_t min, int64_t max) const {
    const json& v = get(key);
    const bool in_range =
        (v.is_number_unsigned() && v.get<uint64_t>() <= static_cast<uint64_t>(max) &&
         static_cast<int64_t>(v.get<uint64_t>()) >= min) ||
        (v.is_number_integer() && !v.is_number_unsigned() && v.get<int64_t>() >= min && v.get<int64_t>() <= max);
    if (!in_range) {
      const std::string bound =
          max == std::numeric_limits<int>::max() ? fmt::format(">= {}", min) : fmt::format("from {} to {}", min, max);
      throw fail(fmt::format("{} must be an integer {}, not {}", field(key), bound, shown(v)));
    }
    return v.get<int64_t>();
  }
  int64_t integer(const char* key, int64_t min, int64_t max, int64_t fallback) const {
    return has(key) ? integer(key, min, max) : fallback;
  }

  double number(const char* key) const {
    const json& v = get(key);
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      throw fail(fmt::format("{} must be a number, not {}", field(key), shown(v)));
    return v.get<double>();
  }
  // A number ≥ 0 where 0 means "off", `fallback` when absent.
  double non_negative(const char* key, double fallback, std::string_view zero_means) const {
    if (!has(key)) return fallback;
    const double x = number(key);
    if (!(x >= 0.0))
      throw fail(fmt::format("{} must not be negative ({} turns it off), not {}", field(key), zero_means, x));
    return x;
  }

  std::string string(const char* key) const {
    const json& v = get(key);
    if (!v.is_string() || v.get<std::string>().empty())
      throw fail(fmt::format("{} must be a non-empty string, not {}", field(key), shown(v)));
    return v.get<std::string>();
  }

  glm::vec3 vec3(const char* key) const {
    const json& v = get(key);
    if (!v.is_array() || v.size() != 3 ||
        !std::all_of(v.begin(), v.end(), [](const json& x) { return x.is_number() && std::isfinite(x.get<double>()); }))
      throw fail(fmt::format("{} must be an array of 3 numbers, not {}", field(key), shown(v)));
    return glm::vec3(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
  }

  glm::vec3 axis(const char* key) const {
    const glm::vec3 a = vec3(key);
    if (!(glm::length(a) > 1e-6f)) throw fail(fmt::format("{} must not be the zero vector", field(key)));
    return glm::normalize(a);
  }

  const json& object(const char* key) const {
    const json& v = get(key);
    if (!v.is_object()) throw fail(fmt::format("{} must be an object, not {}", field(key), shown(v)));
    return v;
  }

 private:
  const json& object_;
  std::string context_;
  std::string prefix_;
  const std::string& source_;
};

const std::vector<std::string> kTopLevel = {
    "version",         "scene",       "camera", "image",   "samples_per_pixel", "clamp_direct", "clamp_indirect",
    "noise_threshold", "min_samples", "block",  "stagger", "dimensions",        "envmap"};
const std::vector<std::string> kKinds = {"animation", "camera_orbit", "light_pendulum", "node_rotation"};

// `"envmap": ["vase", {"object": "mirror", "near": ["frame"]}]`: names, or objects that also
// name the reflector's near objects.
std::vector<EnvironmentMapObject> parse_environment_maps(const json& list, const Fields& top) {
  if (!list.is_array())
    throw top.fail(fmt::format("field 'envmap' must be an array of object names, not {}", shown(list)));
  std::vector<EnvironmentMapObject> out;
  std::set<std::string> seen;
  const auto name = [&](const json& v, const std::string& where) {
    if (!v.is_string() || v.get<std::string>().empty())
      throw top.fail(fmt::format("field '{}' must be an object name, not {}", where, shown(v)));
    return v.get<std::string>();
  };
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string where = fmt::format("envmap[{}]", i);
    EnvironmentMapObject e;
    if (list[i].is_object()) {
      for (const auto& [key, value] : list[i].items())
        if (key != "object" && key != "near")
          throw top.fail(fmt::format("field '{}' has unknown field '{}' (known: object, near)", where, key));
      if (!list[i].contains("object")) throw top.fail(fmt::format("field '{}' needs an 'object'", where));
      e.object = name(list[i]["object"], where + ".object");
      if (list[i].contains("near")) {
        const json& near = list[i]["near"];
        if (!near.is_array()) throw top.fail(fmt::format("field '{}.near' must be an array of object names", where));
        for (size_t k = 0; k < near.size(); ++k) e.near.push_back(name(near[k], fmt::format("{}.near[{}]", where, k)));
      }
    } else {
      e.object = name(list[i], where);
    }
    if (!seen.insert(e.object).second) throw top.fail(fmt::format("field 'envmap' lists '{}' twice", e.object));
    out.push_back(std::move(e));
  }
  return out;
}

Dimension parse_dimension(const json& v, size_t index, const std::string& source) {
  if (!v.is_object()) throw bad_input("dimensions[{}] must be an object, not {}", index, shown(v)).in_file(source);
  Dimension d;
  {
    const Fields f(v, fmt::format("dimensions[{}]", index), "", source);
    d.name = f.string("name");
  }
  const Fields f(v, fmt::format("dimension '{}'", d.name), "", source);
  const std::string kind = f.string("kind");
  std::vector<std::string> allowed = {"name", "kind", "samples"};
  auto allow = [&](std::initializer_list<const char*> keys) {
    allowed.insert(allowed.end(), keys.begin(), keys.end());
    f.allow_only(allowed, fmt::format(" for kind {}", kind));
  };
  if (kind == "animation") {
    d.kind = DimensionKind::Animation;
    allow({"animation"});
    d.target = f.string("animation");
  } else if (kind == "camera_orbit") {
    d.kind = DimensionKind::CameraOrbit;
    allow({"center", "axis", "start_deg", "end_deg"});
    d.center = f.vec3("center");
    d.axis = f.axis("axis");
    d.start = f.number("start_deg");
    d.end = f.number("end_deg");
  } else if (kind == "light_pendulum") {
    d.kind = DimensionKind::LightPendulum;
    allow({"light", "pivot", "axis", "amplitude_deg"});
    d.target = f.string("light");
    d.center = f.vec3("pivot");
    d.axis = f.axis("axis");
    const double amplitude = f.number("amplitude_deg");
    if (amplitude < 0.0 || amplitude > 180.0)
      throw f.fail(fmt::format("field 'amplitude_deg' must be from 0 to 180, not {}", amplitude));
    d.start = -amplitude;
    d.end = amplitude;
  } else if (kind == "node_rotation") {
    d.kind = DimensionKind::NodeRotation;
    allow({"node", "axis", "start_deg", "end_deg"});
    d.target = f.string("node");
    d.axis = f.axis("axis");
    d.start = f.number("start_deg");
    d.end = f.number("end_deg");
  } else {
    throw f.fail(fmt::format("unknown kind '{}' (expected {})", kind, join(kKinds)));
  }
  d.samples = static_cast<int>(f.integer("samples", 1, std::numeric_limits<int>::max()));
  return d;
}

// Rigidly rotates the node's current world placement by `degrees` about the line through
// `point` along `axis`, expressed back as the node's local matrix.
void rotate_about(Scene& scene, int node_index, glm::vec3 point, glm::vec3 axis, double degrees) {
  const glm::dmat4 identity(1.0);
  const glm::dvec3 p(point);
  const glm::dmat4 r = glm::translate(identity, p) * glm::rotate(identity, glm::radians(degrees), glm::dvec3(axis)) *
                       glm::translate(identity, -p);
  Node& node = scene.nodes[static_cast<size_t>(node_index)];
  const glm::dmat4 world = r * glm::dmat4(node.world);
  const glm::dmat4 local =
      node.parent >= 0 ? glm::inverse(glm::dmat4(scene.nodes[static_cast<size_t>(node.parent)].world)) * world : world;
  node.matrix = glm::mat4(local);
  scene.update_world_transforms();
}

}  // namespace

const char* dimension_kind_name(DimensionKind kind) {
  switch (kind) {
    case DimensionKind::Animation: return "animation";
    case DimensionKind::CameraOrbit: return "camera_orbit";
    case DimensionKind::LightPendulum: return "light_pendulum";
    case DimensionKind::NodeRotation: return "node_rotation";
  }
  return "unknown";
}

bool Dimension::wraps() const {
  return (kind == DimensionKind::CameraOrbit || kind == DimensionKind::NodeRotation) &&
         std::abs(std::abs(end - start) - 360.0) < 1e-9;
}

double Dimension::value(int i) const { return value_at(double(i)); }

double Dimension::value_at(double i) const {
  // One sample: the start of the range, except the pendulum, which then hangs at rest.
  if (samples == 1) return kind == DimensionKind::LightPendulum ? 0.5 * (start + end) : start;
  if (wraps()) return start + (end - start) * i / samples;
  if (i == samples - 1) return end;  // exactly, not start + (end − start) rounded
  return start + (end - start) * i / (samples - 1);
}

ParameterSpace ParameterSpace::load(const std::filesystem::path& path) {
  const std::string text = read_text_file(path);
  return parse(text, path.parent_path(), path.string());
}

ParameterSpace ParameterSpace::parse(std::string_view text, const std::filesystem::path& base_dir,
                                     const std::string& source_name) {
  ParameterSpace space;
  space.source_ = source_name;
  json doc;
  try {
    doc = json::parse(text, nullptr, true, /*ignore_comments=*/true);
  } catch (const json::exception& e) {
    std::string what = e.what();
    if (auto close = what.find("] "); what.starts_with("[json.") && close != std::string::npos)
      what.erase(0, close + 2);
    throw bad_input("not valid JSON: {}", what).in_file(source_name);
  }
  if (!doc.is_object()) throw bad_input("a space file must be a JSON object").in_file(source_name);
  const Fields top(doc, "", "", source_name);
  // The version first: a newer file should be refused for its version, not for its new keys.
  {
    const json& v = top.get("version");
    if (!v.is_number_integer() || v.get<int64_t>() != kVersion)
      throw top.fail(fmt::format("unsupported version {} (this reader knows version {})", shown(v), kVersion));
  }
  top.allow_only(kTopLevel);

  const std::filesystem::path scene = top.string("scene");
  space.scene_path_ = (scene.is_absolute() ? scene : base_dir / scene).lexically_normal();
  if (top.has("camera")) space.camera_name_ = top.string("camera");

  const Fields image(top.object("image"), "", "image.", source_name);
  image.allow_only({"width", "height", "supersampling"});
  space.image_.width = static_cast<int>(image.integer("width", 1, kMaxImageSide));
  space.image_.height = static_cast<int>(image.integer("height", 1, kMaxImageSide));
  space.image_.supersampling = static_cast<int>(image.integer("supersampling", 1, kMaxSupersampling, 1));
  space.samples_per_pixel_ = static_cast<int>(top.integer("samples_per_pixel", 1, kMaxSamplesPerPixel, 64));
  RenderQuality& q = space.render_quality_;
  q.clamp_direct = top.non_negative("clamp_direct", q.clamp_direct, "0");
  q.clamp_indirect = top.non_negative("clamp_indirect", q.clamp_indirect, "0");
  q.noise_threshold = top.non_negative("noise_threshold", q.noise_threshold, "0");
  if (top.has("min_samples")) {
    if (!(q.noise_threshold > 0.0)) throw top.fail("field 'min_samples' needs a 'noise_threshold' above 0");
    q.min_samples = static_cast<int>(top.integer("min_samples", 1, space.samples_per_pixel_));
  } else if (q.noise_threshold > 0.0) {
    q.min_samples = std::min(q.min_samples, space.samples_per_pixel_);
  }

  const json& dims = top.get("dimensions");
  if (!dims.is_array() || dims.empty())
    throw top.fail(fmt::format("field 'dimensions' must be a non-empty array, not {}", shown(dims)));
  std::set<std::string> names;
  for (size_t i = 0; i < dims.size(); ++i) {
    Dimension d = parse_dimension(dims[i], i, source_name);
    if (!names.insert(d.name).second) throw top.fail(fmt::format("dimension name '{}' is used twice", d.name));
    if (space.sample_count_ > kMaxSampleCount / static_cast<size_t>(d.samples))
      throw top.fail(fmt::format("the space has more than {} samples", kMaxSampleCount));
    space.sample_count_ *= static_cast<size_t>(d.samples);
    space.dimensions_.push_back(std::move(d));
  }

  if (top.has("envmap")) space.listed_environment_maps_ = parse_environment_maps(top.get("envmap"), top);

  space.block_size_.assign(space.dimensions_.size(), 8);
  if (top.has("block")) {
    const json& block = top.get("block");
    if (!block.is_array() || block.size() != space.dimensions_.size())
      throw top.fail(fmt::format("field 'block' must be an array with one size per dimension ({}), not {}",
                                 space.dimensions_.size(), shown(block)));
    for (size_t i = 0; i < block.size(); ++i) {
      const json& b = block[i];
      if (!b.is_number_integer() || b.get<int64_t>() < 1)
        throw top.fail(fmt::format("field 'block[{}]' must be an integer >= 1, not {}", i, shown(b)));
      space.block_size_[i] = static_cast<int>(std::min<int64_t>(b.get<int64_t>(), std::numeric_limits<int>::max()));
    }
  }
  if (top.has("stagger")) {
    const json& stagger = top.get("stagger");
    if (!stagger.is_boolean())
      throw top.fail(fmt::format("field 'stagger' must be true or false, not {}", shown(stagger)));
    space.block_grids_ = stagger.get<bool>() ? kBlockStaggers : 1;
  }
  // A block never exceeds its dimension: 8 over 4 samples is one block of 4.
  for (size_t i = 0; i < space.dimensions_.size(); ++i)
    space.block_size_[i] = std::min(space.block_size_[i], space.dimensions_[i].samples);
  return space;
}

std::vector<int> ParameterSpace::multi_index(size_t linear) const {
  if (linear >= sample_count_)
    throw internal_error("sample {} is out of range (the space has {})", linear, sample_count_).in_file(source_);
  std::vector<int> index(dimensions_.size());
  for (size_t d = 0; d < dimensions_.size(); ++d) {
    const size_t n = static_cast<size_t>(dimensions_[d].samples);
    index[d] = static_cast<int>(linear % n);
    linear /= n;
  }
  return index;
}

size_t ParameterSpace::linear_index(std::span<const int> index) const {
  if (index.size() != dimensions_.size())
    throw internal_error("a sample index needs {} components, not {}", dimensions_.size(), index.size());
  size_t linear = 0;
  for (size_t d = dimensions_.size(); d-- > 0;) {
    if (index[d] < 0 || index[d] >= dimensions_[d].samples)
      throw internal_error("index {} is out of range along dimension '{}'", index[d], dimensions_[d].name);
    linear = linear * static_cast<size_t>(dimensions_[d].samples) + static_cast<size_t>(index[d]);
  }
  return linear;
}

std::vector<double> ParameterSpace::parameter_values(size_t linear) const {
  const std::vector<int> index = multi_index(linear);
  std::vector<double> values(dimensions_.size());
  for (size_t d = 0; d < dimensions_.size(); ++d) values[d] = dimensions_[d].value(index[d]);
  return values;
}

std::vector<int> ParameterSpace::block_origin(int stagger) const {
  if (stagger < 0 || stagger >= kBlockStaggers) throw internal_error("block stagger {} is out of range", stagger);
  std::vector<int> origin(dimensions_.size(), 0);
  for (size_t d = 0; d < dimensions_.size(); ++d)
    if (dimensions_[d].samples > block_size_[d]) origin[d] = block_size_[d] * stagger / kBlockStaggers;
  return origin;
}

// Along one dimension a staggered grid is the aligned one moved back by `lead` samples, so
// sample i lies in block (i + lead) / size.
static int stagger_lead(int size, int origin) { return (size - origin) % size; }

std::vector<int> ParameterSpace::block_grid(int stagger) const {
  const std::vector<int> origin = block_origin(stagger);
  std::vector<int> grid(dimensions_.size());
  for (size_t d = 0; d < dimensions_.size(); ++d)
    grid[d] = (dimensions_[d].samples - 1 + stagger_lead(block_size_[d], origin[d])) / block_size_[d] + 1;
  return grid;
}

size_t ParameterSpace::block_count(int stagger) const {
  size_t count = 1;
  for (int g : block_grid(stagger)) count *= static_cast<size_t>(g);
  return count;
}

size_t ParameterSpace::block_of(size_t linear, int stagger) const {
  const std::vector<int> index = multi_index(linear);
  const std::vector<int> grid = block_grid(stagger);
  const std::vector<int> origin = block_origin(stagger);
  size_t block = 0;
  for (size_t d = dimensions_.size(); d-- > 0;) {
    const int b = (index[d] + stagger_lead(block_size_[d], origin[d])) / block_size_[d];
    block = block * static_cast<size_t>(grid[d]) + static_cast<size_t>(b);
  }
  return block;
}

ParameterSpace::BlockRange ParameterSpace::block_range(size_t block, int stagger) const {
  if (block >= block_count(stagger))
    throw internal_error("block {} is out of range (the space has {})", block, block_count(stagger)).in_file(source_);
  const std::vector<int> grid = block_grid(stagger);
  const std::vector<int> origin = block_origin(stagger);
  BlockRange range;
  for (size_t d = 0; d < dimensions_.size(); ++d) {
    const int b = static_cast<int>(block % static_cast<size_t>(grid[d]));
    block /= static_cast<size_t>(grid[d]);
    const int lead = stagger_lead(block_size_[d], origin[d]);
    const int first = std::max(0, b * block_size_[d] - lead);
    const int end = std::min(dimensions_[d].samples, (b + 1) * block_size_[d] - lead);
    range.first.push_back(first);
    range.count.push_back(end - first);
  }
  return range;
}

std::vector<size_t> ParameterSpace::block_samples(size_t block, int stagger) const {
  const BlockRange range = block_range(block, stagger);
  size_t total = 1;
  for (int c : range.count) total *= static_cast<size_t>(c);
  std::vector<size_t> samples;
  samples.reserve(total);
  // Walking the box with the first dimension fastest visits linear indices in ascending order.
  std::vector<int> offset(dimensions_.size(), 0), index(dimensions_.size());
  for (size_t k = 0; k < total; ++k) {
    for (size_t d = 0; d < dimensions_.size(); ++d) index[d] = range.first[d] + offset[d];
    samples.push_back(linear_index(index));
    for (size_t d = 0; d < dimensions_.size(); ++d) {
      if (++offset[d] < range.count[d]) break;
      offset[d] = 0;
    }
  }
  return samples;
}

void ParameterSpace::bind(const Scene& scene) {
  try {
    auto names = [](const auto& items) {
      std::vector<std::string> out;
      for (const auto& item : items) out.push_back(item.name);
      return out.empty() ? std::string("none") : join(out);
    };
    if (scene.cameras.empty()) throw bad_input("the scene has no camera");
    camera_index_ = 0;
    if (!camera_name_.empty()) {
      camera_index_ = -1;
      for (size_t i = 0; i < scene.cameras.size(); ++i)
        if (scene.cameras[i].name == camera_name_) camera_index_ = static_cast<int>(i);
      if (camera_index_ < 0)
        throw bad_input("field 'camera': the scene has no camera node '{}' (cameras: {})", camera_name_,
                        names(scene.cameras));
    }
    target_index_.assign(dimensions_.size(), -1);
    for (size_t d = 0; d < dimensions_.size(); ++d) {
      Dimension& dim = dimensions_[d];
      int& target = target_index_[d];
      switch (dim.kind) {
        case DimensionKind::Animation:
          for (size_t i = 0; i < scene.animations.size(); ++i)
            if (scene.animations[i].name == dim.target) target = static_cast<int>(i);
          if (target < 0)
            throw bad_input("dimension '{}': unknown animation '{}' (the scene has: {})", dim.name, dim.target,
                            names(scene.animations));
          dim.start = scene.animations[static_cast<size_t>(target)].start_time;
          dim.end = scene.animations[static_cast<size_t>(target)].end_time;
          break;
        case DimensionKind::CameraOrbit: target = camera_index_; break;
        case DimensionKind::LightPendulum:
          for (size_t i = 0; i < scene.lights.size(); ++i)
            if (scene.lights[i].name == dim.target) target = static_cast<int>(i);
          if (target < 0)
            throw bad_input("dimension '{}': unknown light '{}' (lights, by node name: {})", dim.name, dim.target,
                            names(scene.lights));
          break;
        case DimensionKind::NodeRotation:
          target = scene.find_node(dim.target);
          if (target < 0) throw bad_input("dimension '{}': unknown node '{}'", dim.name, dim.target);
          break;
      }
    }
    for (size_t d = 0; d < dimensions_.size(); ++d) classify_motion(scene, d);
    bind_environment_maps(scene);
    base_nodes_ = scene.nodes;
    bound_ = true;
  } catch (Error& e) {
    throw e.in_file(source_);
  }
}

bool is_reflective(const Material& material) {
  if (material.transmission > 0.0f || material.is_emissive() || material.roughness > 0.5f) return false;
  return material.metallic >= 0.5f || material.roughness <= 0.2f;
}

void ParameterSpace::bind_environment_maps(const Scene& scene) {
  const auto object_index = [&](const std::string& name, const std::string& role) {
    for (size_t i = 0; i < scene.objects.size(); ++i)
      if (scene.objects[i].name == name) return static_cast<int>(i);
    throw bad_input("field 'envmap': {} '{}' is not an object of the scene", role, name);
  };
  environment_maps_.clear();
  if (listed_environment_maps_) {
    for (EnvironmentMapObject e : *listed_environment_maps_) {
      e.index = object_index(e.object, "reflector");
      e.near_indices.clear();
      for (const std::string& near : e.near) {
        const int n = object_index(near, fmt::format("near object of '{}'", e.object));
        if (n == e.index) throw bad_input("field 'envmap': '{}' lists itself as a near object", e.object);
        e.near_indices.push_back(n);
      }
      environment_maps_.push_back(std::move(e));
    }
    return;
  }
  for (size_t i = 0; i < scene.objects.size(); ++i)
    if (is_reflective(scene.material_of(scene.objects[i])))
      environment_maps_.push_back(EnvironmentMapObject{
          .object = scene.objects[i].name, .near = {}, .index = static_cast<int>(i), .near_indices = {}});
}

void ParameterSpace::classify_motion(const Scene& scene, size_t d) {
  Dimension& dim = dimensions_[d];
  const int target = target_index_[d];
  // The nodes the dimension sets or turns; whatever hangs below them moves with them.
  std::vector<int> moved;
  switch (dim.kind) {
    case DimensionKind::Animation: {
      const Animation& animation = scene.animations[static_cast<size_t>(target)];
      if (animation.channels.empty())
        throw bad_input("dimension '{}': animation '{}' has no channels, so it changes nothing", dim.name, dim.target);
      for (const AnimationChannel& channel : animation.channels) moved.push_back(channel.node);
      break;
    }
    case DimensionKind::CameraOrbit: moved.push_back(scene.cameras[static_cast<size_t>(target)].node); break;
    case DimensionKind::LightPendulum: moved.push_back(scene.lights[static_cast<size_t>(target)].node); break;
    case DimensionKind::NodeRotation: moved.push_back(target); break;
  }
  std::vector<bool> below(scene.nodes.size(), false);
  std::vector<int> stack(moved.begin(), moved.end());
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    if (n < 0 || size_t(n) >= below.size() || below[size_t(n)]) continue;
    below[size_t(n)] = true;
    for (int child : scene.nodes[size_t(n)].children) stack.push_back(child);
  }
  dim.moves.clear();
  bool moves_camera = false, moves_more = false;
  const int camera_node = scene.cameras[static_cast<size_t>(camera_index_)].node;
  if (camera_node >= 0 && below[size_t(camera_node)]) {
    moves_camera = true;
    dim.moves.push_back("camera '" + scene.cameras[static_cast<size_t>(camera_index_)].name + "'");
  }
  for (const Object& object : scene.objects)
    if (object.node >= 0 && below[size_t(object.node)]) {
      moves_more = true;
      dim.moves.push_back("object '" + object.name + "'");
    }
  for (const Light& light : scene.lights)
    if (light.node >= 0 && below[size_t(light.node)]) {
      moves_more = true;
      dim.moves.push_back("light '" + light.name + "'");
    }
  dim.viewpoint = moves_camera && !moves_more;
}

Scene ParameterSpace::load_scene() {
  Scene scene = load_gltf(scene_path_.string());
  bind(scene);
  return scene;
}

void ParameterSpace::apply(Scene& scene, size_t linear) const {
  const std::vector<int> index = multi_index(linear);
  try {
    apply_at(scene, std::vector<double>(index.begin(), index.end()));
  } catch (Error& e) {
    throw e.at_sample(static_cast<int64_t>(linear));
  }
}

void ParameterSpace::apply_at(Scene& scene, std::span<const double> index) const {
  if (!bound_) throw internal_error("ParameterSpace::apply before bind").in_file(source_);
  if (scene.nodes.size() != base_nodes_.size())
    throw internal_error("the scene is not the one the parameter space was bound to").in_file(source_);
  if (index.size() != dimensions_.size())
    throw internal_error("{} parameter indices for {} dimensions", index.size(), dimensions_.size()).in_file(source_);
  for (size_t i = 0; i < base_nodes_.size(); ++i) {
    Node& node = scene.nodes[i];
    node.translation = base_nodes_[i].translation;
    node.rotation = base_nodes_[i].rotation;
    node.scale = base_nodes_[i].scale;
    node.matrix = base_nodes_[i].matrix;
  }
  scene.update_world_transforms();
  try {
    for (size_t d = 0; d < dimensions_.size(); ++d) {
      const Dimension& dim = dimensions_[d];
      const double v = dim.value_at(index[d]);
      const int target = target_index_[d];
      switch (dim.kind) {
        case DimensionKind::Animation: scene.apply_animation(dim.target, static_cast<float>(v)); break;
        case DimensionKind::CameraOrbit:
          rotate_about(scene, scene.cameras[static_cast<size_t>(target)].node, dim.center, dim.axis, v);
          break;
        case DimensionKind::LightPendulum:
          rotate_about(scene, scene.lights[static_cast<size_t>(target)].node, dim.center, dim.axis, v);
          break;
        case DimensionKind::NodeRotation: {
          const glm::vec3 origin(scene.nodes[static_cast<size_t>(target)].world[3]);
          rotate_about(scene, target, origin, dim.axis, v);
          break;
        }
      }
    }
  } catch (Error& e) {
    throw e.in_file(source_);
  }
}

std::vector<size_t> parse_sample_list(std::string_view list, size_t count) {
  auto trim = [](std::string_view s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
    return s;
  };
  auto index = [&](std::string_view item, std::string_view text) {
    text = trim(text);
    size_t value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (text.empty() || ec != std::errc() || end != text.data() + text.size())
      throw usage_error("sample list '{}': '{}' is not a sample index or an inclusive range like 0-15", list, item);
    if (value >= count)
      throw usage_error("sample list '{}': sample {} is out of range (the space has {} samples{})", list, value, count,
                        count ? fmt::format(", 0-{}", count - 1) : "");
    return value;
  };
  if (trim(list).empty()) throw usage_error("the sample list is empty");
  std::vector<size_t> samples;
  size_t begin = 0;
  while (begin <= list.size()) {
    const size_t comma = std::min(list.find(',', begin), list.size());
    const std::string_view item = trim(list.substr(begin, comma - begin));
    if (item.empty()) throw usage_error("sample list '{}' has an empty item", list);
    const size_t dash = item.find('-');
    const size_t first = index(item, item.substr(0, dash));
    const size_t last = dash == std::string_view::npos ? first : index(item, item.substr(dash + 1));
    if (first > last) throw usage_error("sample list '{}': range '{}' runs backwards", list, item);
    for (size_t s = first; s <= last; ++s) samples.push_back(s);
    begin = comma + 1;
  }
  std::sort(samples.begin(), samples.end());
  samples.erase(std::unique(samples.begin(), samples.end()), samples.end());
  return samples;
}

}  // namespace rayfold

namespace rayfold {

std::string format_sample_list(std::span<const size_t> samples) {
  std::vector<size_t> sorted(samples.begin(), samples.end());
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  std::string out;
  for (size_t i = 0; i < sorted.size();) {
    size_t j = i;
    while (j + 1 < sorted.size() && sorted[j + 1] == sorted[j] + 1) ++j;
    if (!out.empty()) out += ',';
    out += j == i ? fmt::format("{}", sorted[i]) : fmt::format("{}-{}", sorted[i], sorted[j]);
    i = j + 1;
  }
  return out;
}

}  // namespace rayfold
