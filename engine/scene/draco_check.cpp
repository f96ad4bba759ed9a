// KHR_draco_mesh_compression pre-validation (see draco_check.h). Every Draco stream is decoded
// here and then once more by tinygltf: decoding twice is the price of not replacing tinygltf's
// Draco path, and is cheap for the meshes Rayfold loads. The buffer lookup mirrors tinygltf 2.7
// (ParseBuffer, LoadExternalFile, DecodeDataURI) so the bytes checked are the bytes it decodes.

#include "engine/scene/draco_check.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>

#include <draco/compression/decode.h>
#include <draco/mesh/mesh.h>
#include <tiny_gltf.h>  // declarations only: data: URIs and files are read as tinygltf reads them

#include "engine/core/error.h"
#include "engine/scene/gltf_uri.h"

namespace rayfold::draco_check {
namespace {

using nlohmann::json;

constexpr int kByte = 5120, kUnsignedByte = 5121, kShort = 5122, kUnsignedShort = 5123, kUnsignedInt = 5125,
              kFloat = 5126;

const json& member(const json& object, const char* key) {
  static const json null;
  if (!object.is_object()) return null;
  auto it = object.find(key);
  return it == object.end() ? null : *it;
}

std::optional<uint64_t> natural(const json& v) {
  if (v.is_number_unsigned()) return v.get<uint64_t>();
  if (v.is_number_integer() && v.get<int64_t>() >= 0) return static_cast<uint64_t>(v.get<int64_t>());
  return std::nullopt;
}

std::optional<size_t> index_into(const json& v, const json& array) {
  const std::optional<uint64_t> i = natural(v);
  if (!i || !array.is_array() || *i >= array.size()) return std::nullopt;
  return static_cast<size_t>(*i);
}

// A glTF accessor as far as the Draco decoding in tinygltf depends on it.
struct Accessor {
  uint64_t count = 0;
  int component_type = 0;
  int components = 0;  // of its type; 0 for a matrix or unknown type
};

Accessor read_accessor(const json& accessors, size_t index, const std::string& what) {
  const json& a = accessors[index];
  Accessor out;
  const std::optional<uint64_t> count = natural(member(a, "count"));
  const json& component_type = member(a, "componentType");
  const json& type = member(a, "type");
  if (!count || !component_type.is_number_integer() || !type.is_string())
    throw bad_input("KHR_draco_mesh_compression: {} accessor {} needs a 'count', 'componentType' and 'type'", what,
                    index);
  out.count = *count;
  out.component_type = static_cast<int>(std::clamp<int64_t>(component_type.get<int64_t>(), -1, 1 << 20));
  const std::string& t = type.get_ref<const std::string&>();
  out.components = t == "SCALAR" ? 1 : t == "VEC2" ? 2 : t == "VEC3" ? 3 : t == "VEC4" ? 4 : 0;
  return out;
}

class Checker {
 public:
  Checker(const Input& input, Files& files) : in_(input), files_(files) {
    auto array = [&](const char* key) -> const json& {
      static const json empty = json::array();
      const json& v = member(in_.doc, key);
      return v.is_array() ? v : empty;
    };
    meshes_ = &array("meshes");
    views_ = &array("bufferViews");
    buffers_ = &array("buffers");
    accessors_ = &array("accessors");
  }

  bool run() {
    bool any = false;
    for (size_t m = 0; m < meshes_->size(); ++m) {
      const json& mesh = (*meshes_)[m];
      const json& primitives = member(mesh, "primitives");
      if (!primitives.is_array()) continue;
      const json& name = member(mesh, "name");
      const std::string mesh_name = name.is_string() && !name.get_ref<const std::string&>().empty()
                                        ? name.get<std::string>()
                                        : "mesh" + std::to_string(m);
      for (size_t p = 0; p < primitives.size(); ++p) {
        const json& ext = member(member(primitives[p], "extensions"), "KHR_draco_mesh_compression");
        if (ext.is_null()) continue;
        any = true;
        try {
          check_primitive(primitives[p], ext);
        } catch (Error& e) {
          if (primitives.size() > 1) throw e.for_object(mesh_name + " (primitive " + std::to_string(p) + ")");
          throw e.for_object(mesh_name);
        }
      }
    }
    return any;
  }

 private:
  static Error fail(std::string_view why) { return bad_input("KHR_draco_mesh_compression: {}", why); }

  void check_primitive(const json& prim, const json& ext) {
    // References, on the JSON alone: tinygltf follows them without bounds checks.
    if (!ext.is_object()) throw fail("the extension is not an object");
    const std::optional<size_t> view_index = index_into(member(ext, "bufferView"), *views_);
    if (!view_index) throw fail("'bufferView' is missing or out of range");
    const json& view = (*views_)[*view_index];
    const std::optional<size_t> buffer_index = index_into(member(view, "buffer"), *buffers_);
    if (!buffer_index) throw fail("the buffer view's 'buffer' is missing or out of range");
    const json& offset_value = member(view, "byteOffset");
    const std::optional<uint64_t> offset = offset_value.is_null() ? std::optional<uint64_t>(0) : natural(offset_value);
    if (!offset) throw fail("the buffer view's 'byteOffset' is invalid");
    const std::optional<uint64_t> length = natural(member(view, "byteLength"));
    if (!length) throw fail("the buffer view's 'byteLength' is missing or invalid");

    const std::optional<size_t> indices_index = index_into(member(prim, "indices"), *accessors_);
    if (!indices_index) throw fail("the primitive needs an in-range 'indices' accessor");
    const Accessor indices = read_accessor(*accessors_, *indices_index, "the indices");
    if (indices.components != 1 || (indices.component_type != kUnsignedByte &&
                                    indices.component_type != kUnsignedShort && indices.component_type != kUnsignedInt))
      throw fail("the indices accessor must be unsigned byte, short or int scalars");

    const json& draco_attributes = member(ext, "attributes");
    if (!draco_attributes.is_object()) throw fail("'attributes' is missing");
    const json& attributes = member(prim, "attributes");
    struct Expected {
      std::string name;
      uint32_t id;
      Accessor accessor;
    };
    std::vector<Expected> expected;
    for (const auto& [name, id] : draco_attributes.items()) {
      const std::optional<uint64_t> unique_id = natural(id);
      // tinygltf reads the id as an int.
      if (!unique_id || *unique_id > static_cast<uint64_t>(std::numeric_limits<int>::max()))
        throw fail(fmt::format("attribute '{}' has an invalid Draco id", name));
      const std::optional<size_t> accessor = index_into(member(attributes, name.c_str()), *accessors_);
      if (!accessor) throw fail(fmt::format("attribute '{}' has no in-range accessor in the primitive", name));
      const Accessor a = read_accessor(*accessors_, *accessor, "the " + name);
      if (a.components == 0) throw fail(fmt::format("attribute '{}' must be a SCALAR or VECn accessor", name));
      if (a.component_type != kByte && a.component_type != kUnsignedByte && a.component_type != kShort &&
          a.component_type != kUnsignedShort && a.component_type != kUnsignedInt && a.component_type != kFloat)
        throw fail(fmt::format("attribute '{}' has an invalid component type {}", name, a.component_type));
      expected.push_back({name, static_cast<uint32_t>(*unique_id), a});
    }

    // The bytes.
    const std::span<const unsigned char> buffer = buffer_bytes(*buffer_index);
    if (*offset > buffer.size() || *length > buffer.size() - *offset)
      throw fail("the buffer view does not fit in its buffer");
    const draco::Mesh& mesh = decode(*view_index, buffer.subspan(*offset, *length));

    // The decoded mesh against what the extension and the accessors promise.
    const uint64_t faces = mesh.num_faces(), points = mesh.num_points();
    if (faces == 0 || points == 0) throw fail("the Draco mesh has no triangles");
    if (indices.count != 3 * faces)
      throw fail(fmt::format("the indices accessor's count is {}, but the Draco mesh has {} triangles ({} indices)",
                             indices.count, faces, 3 * faces));
    const uint64_t max_index = indices.component_type == kUnsignedByte    ? 0xffu
                               : indices.component_type == kUnsignedShort ? 0xffffu
                                                                          : 0xffffffffu;
    if (points - 1 > max_index)
      throw fail(fmt::format("the Draco mesh's {} points do not fit the indices accessor's component type", points));
    for (draco::FaceIndex f(0); f < mesh.num_faces(); ++f)
      for (int c = 0; c < 3; ++c)
        if (mesh.face(f)[c].value() >= points)
          throw fail(fmt::format("a Draco triangle refers to point {} of {}", mesh.face(f)[c].value(), points));
    for (const Expected& e : expected) {
      const draco::PointAttribute* att = mesh.GetAttributeByUniqueId(e.id);
      if (!att)
        throw fail(
            fmt::format("attribute '{}' refers to Draco attribute id {}, which the Draco mesh lacks", e.name, e.id));
      if (att->num_components() != e.accessor.components)
        throw fail(fmt::format("attribute '{}' has {} components in the Draco mesh but {} in its accessor", e.name,
                               att->num_components(), e.accessor.components));
      if (e.accessor.count != points)
        throw fail(fmt::format("attribute '{}' has an accessor count of {}, but the Draco mesh has {} points", e.name,
                               e.accessor.count, points));
      const uint64_t values = att->size();
      const uint64_t stride = att->byte_stride() > 0 ? static_cast<uint64_t>(att->byte_stride()) : 0;
      if (!att->buffer() || stride == 0 || att->byte_offset() < 0 ||
          att->buffer()->data_size() < static_cast<uint64_t>(att->byte_offset()) + values * stride)
        throw fail(fmt::format("attribute '{}' has no valid data in the Draco mesh", e.name));
      if (att->is_mapping_identity() ? values < points : att->indices_map_size() < points)
        throw fail(fmt::format("attribute '{}' has values for fewer than the Draco mesh's {} points", e.name, points));
      if (!att->is_mapping_identity())
        for (draco::PointIndex i(0); i < mesh.num_points(); ++i)
          if (att->mapped_index(i).value() >= values)
            throw fail(fmt::format("attribute '{}' maps a point to a value that does not exist", e.name));
    }
  }

  const draco::Mesh& decode(size_t view, std::span<const unsigned char> bytes) {
    if (auto it = decoded_.find(view); it != decoded_.end()) return *it->second;
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    const auto type = draco::Decoder::GetEncodedGeometryType(&buffer);
    if (!type.ok())
      throw fail(fmt::format("the Draco data could not be decoded: {}", type.status().error_msg_string()));
    if (type.value() != draco::TRIANGULAR_MESH) throw fail("the Draco data is not a triangle mesh");
    std::unique_ptr<draco::Mesh> mesh;
    try {
      draco::Decoder decoder;
      auto result = decoder.DecodeMeshFromBuffer(&buffer);
      if (!result.ok())
        throw fail(fmt::format("the Draco data could not be decoded: {}", result.status().error_msg_string()));
      mesh = std::move(result).value();
    } catch (const std::bad_alloc&) {
      // A corrupt header can claim more points than memory holds.
      throw fail("the Draco data could not be decoded: it claims more data than fits in memory");
    } catch (const std::length_error&) {
      throw fail("the Draco data could not be decoded: it claims more data than fits in memory");
    }
    if (!mesh) throw fail("the Draco data could not be decoded");
    return *decoded_.emplace(view, std::move(mesh)).first->second;
  }

  // Buffer `index`'s bytes, found as tinygltf finds them; anything it would refuse is refused here.
  std::span<const unsigned char> buffer_bytes(size_t index) {
    if (auto it = bytes_.find(index); it != bytes_.end()) return it->second;
    const json& buffer = (*buffers_)[index];
    const std::optional<uint64_t> length = natural(member(buffer, "byteLength"));
    if (!length) throw bad_input("buffer {} has no valid 'byteLength'", index);
    const json& uri_value = member(buffer, "uri");
    if (!uri_value.is_null() && !uri_value.is_string()) throw bad_input("buffer {}'s 'uri' is not a string", index);
    const std::string uri = uri_value.is_string() ? uri_value.get<std::string>() : std::string();
    std::span<const unsigned char> bytes;
    if (uri.empty()) {
      if (!in_.binary) throw bad_input("buffer {} has no 'uri'", index);
      if (in_.bin.empty()) throw bad_input("buffer {} is the GLB's BIN chunk, which is missing or malformed", index);
      if (*length > in_.bin.size())
        throw bad_input("buffer {}'s byteLength {} exceeds the GLB's BIN chunk ({} bytes)", index, *length,
                        in_.bin.size());
      bytes = {reinterpret_cast<const unsigned char*>(in_.bin.data()), static_cast<size_t>(*length)};
    } else if (tinygltf::IsDataURI(uri)) {
      std::vector<unsigned char> data;
      std::string mime;
      if (!tinygltf::DecodeDataURI(&data, mime, uri, static_cast<size_t>(*length), true))
        throw bad_input("buffer {}'s data: URI does not decode to its byteLength of {} bytes", index, *length);
      bytes = data_uris_.emplace(index, std::move(data)).first->second;
    } else {
      const std::string path = find_external_file(uri, in_.base_dir);
      if (path.empty()) throw bad_input("buffer {}'s file '{}' was not found", index, uri);
      auto it = files_.find(path);
      if (it == files_.end()) {
        std::vector<unsigned char> data;
        std::string err;
        if (!tinygltf::ReadWholeFile(&data, &err, path, nullptr))
          throw bad_input("cannot read buffer {}'s file '{}'", index, path);
        it = files_.emplace(path, std::move(data)).first;
      }
      if (it->second.size() != *length)
        throw bad_input("buffer {}'s file '{}' has {} bytes, not its byteLength of {}", index, path, it->second.size(),
                        *length);
      bytes = it->second;
    }
    bytes_.emplace(index, bytes);
    return bytes;
  }

  const Input& in_;
  Files& files_;
  const json* meshes_;
  const json* views_;
  const json* buffers_;
  const json* accessors_;
  std::map<size_t, std::span<const unsigned char>> bytes_;  // buffer → its bytes
  std::map<size_t, std::vector<unsigned char>> data_uris_;  // buffer → decoded data: URI
  std::map<size_t, std::unique_ptr<draco::Mesh>> decoded_;  // buffer view → decoded mesh
};

}  // namespace

std::span<const std::byte> glb_bin_chunk(std::span<const std::byte> glb) {
  if (glb.size() < 20) return {};
  auto u32 = [&](uint64_t at) {
    uint32_t v = 0;
    std::memcpy(&v, glb.data() + at, 4);
    return uint64_t{v};
  };
  const uint64_t length = u32(8), json_end = 20 + u32(12);
  // No BIN chunk, or a container tinygltf refuses in its own words.
  if (length > glb.size() || json_end + 8 > length) return {};
  if (u32(json_end + 4) != 0x004E4942u) return {};  // "BIN\0"
  const uint64_t chunk = u32(json_end);
  if (json_end + 8 + chunk > length)
    throw bad_input("the GLB's BIN chunk ({} bytes) runs past the end of the file", chunk);
  return glb.subspan(static_cast<size_t>(json_end + 8), static_cast<size_t>(chunk));
}

bool check(const Input& input, Files& files) { return Checker(input, files).run(); }

}  // namespace rayfold::draco_check
