#include "engine/scene/glb_packing.h"

#include <cstdint>
#include <cstring>
#include <string>

#include <tiny_gltf.h>  // declarations only: data: URIs decode as tinygltf decodes them
#include <nlohmann/json.hpp>

#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/scene/gltf_uri.h"

namespace rayfold {
namespace {

namespace fs = std::filesystem;
using ordered_json = nlohmann::ordered_json;

constexpr uint32_t kGlbMagic = 0x46546C67;   // "glTF"
constexpr uint32_t kJsonChunk = 0x4E4F534A;  // "JSON"
constexpr uint32_t kBinChunk = 0x004E4942;   // "BIN\0"

bool is_glb(std::span<const std::byte> bytes) { return bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0; }

// The bytes a uri names: a data: URI decoded, or the side-car file beside the glTF.
std::vector<unsigned char> uri_bytes(const std::string& uri, const fs::path& base_dir, const std::string& what,
                                     std::string* mime = nullptr) {
  if (tinygltf::IsDataURI(uri)) {
    std::vector<unsigned char> data;
    std::string type;
    if (!tinygltf::DecodeDataURI(&data, type, uri, 0, false)) throw bad_input("{}'s data: URI does not decode", what);
    if (mime) *mime = type;
    return data;
  }
  const std::string path = find_external_file(uri, base_dir.string());
  if (path.empty()) throw bad_input("{}'s file '{}' was not found", what, uri);
  const std::vector<std::byte> data = read_file(path);
  const auto* first = reinterpret_cast<const unsigned char*>(data.data());
  return {first, first + data.size()};
}

// glTF allows PNG and JPEG images: told by their signatures, since a uri's ending may lie.
std::string image_mime_type(const std::vector<unsigned char>& data, const std::string& what) {
  static const unsigned char png[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  if (data.size() >= sizeof png && std::memcmp(data.data(), png, sizeof png) == 0) return "image/png";
  if (data.size() >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF) return "image/jpeg";
  throw bad_input("{} is neither PNG nor JPEG", what);
}

uint64_t natural(const ordered_json& v, const std::string& what) {
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<int64_t>() >= 0))
    throw bad_input("{} is not a non-negative integer", what);
  return v.get<uint64_t>();
}

void append_u32(std::vector<std::byte>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(std::byte((v >> (8 * i)) & 0xFF));
}

std::vector<std::byte> repack(const fs::path& path) {
  const std::string text = read_text_file(path);
  ordered_json doc;
  try {
    doc = ordered_json::parse(text);
  } catch (const ordered_json::exception& e) {
    throw bad_input("not valid glTF JSON: {}", e.what());
  }
  if (!doc.is_object()) throw bad_input("not valid glTF: the JSON document is not an object");
  const fs::path base_dir = path.parent_path();

  std::vector<unsigned char> bin;
  const auto align = [&](size_t to) { bin.resize((bin.size() + to - 1) / to * to, 0); };
  std::vector<uint64_t> buffer_offset;
  if (doc.contains("buffers")) {
    if (!doc["buffers"].is_array()) throw bad_input("'buffers' is not an array");
    for (size_t b = 0; b < doc["buffers"].size(); ++b) {
      const ordered_json& buffer = doc["buffers"][b];
      const std::string what = "buffer " + std::to_string(b);
      if (!buffer.is_object() || !buffer.contains("uri") || !buffer["uri"].is_string())
        throw bad_input("{} has no 'uri' (a .gltf buffer needs one)", what);
      const uint64_t length = natural(buffer.value("byteLength", ordered_json()), what + "'s byteLength");
      const std::vector<unsigned char> data = uri_bytes(buffer["uri"].get<std::string>(), base_dir, what);
      if (data.size() != length)
        throw bad_input("{} holds {} bytes, not its byteLength of {}", what, data.size(), length);
      align(8);
      buffer_offset.push_back(bin.size());
      bin.insert(bin.end(), data.begin(), data.end());
    }
  }
  if (doc.contains("bufferViews")) {
    if (!doc["bufferViews"].is_array()) throw bad_input("'bufferViews' is not an array");
    for (size_t v = 0; v < doc["bufferViews"].size(); ++v) {
      ordered_json& view = doc["bufferViews"][v];
      const std::string what = "bufferView " + std::to_string(v);
      if (!view.is_object()) throw bad_input("{} is not an object", what);
      const uint64_t buffer = natural(view.value("buffer", ordered_json()), what + "'s buffer");
      if (buffer >= buffer_offset.size()) throw bad_input("{} names buffer {}, which does not exist", what, buffer);
      const uint64_t offset = view.contains("byteOffset") ? natural(view["byteOffset"], what + "'s byteOffset") : 0;
      view["buffer"] = 0;
      view["byteOffset"] = buffer_offset[buffer] + offset;
    }
  }
  if (doc.contains("images")) {
    if (!doc["images"].is_array()) throw bad_input("'images' is not an array");
    for (size_t i = 0; i < doc["images"].size(); ++i) {
      ordered_json& image = doc["images"][i];
      const std::string what = "image " + std::to_string(i);
      if (!image.is_object() || !image.contains("uri")) continue;  // already in a buffer view
      if (!image["uri"].is_string()) throw bad_input("{}'s 'uri' is not a string", what);
      std::string mime;
      const std::vector<unsigned char> data = uri_bytes(image["uri"].get<std::string>(), base_dir, what, &mime);
      if (mime.empty() || mime == "application/octet-stream") mime = image_mime_type(data, what);
      align(4);
      if (!doc.contains("bufferViews")) doc["bufferViews"] = ordered_json::array();
      doc["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", data.size()}});
      bin.insert(bin.end(), data.begin(), data.end());
      image.erase("uri");
      image["bufferView"] = doc["bufferViews"].size() - 1;
      image["mimeType"] = mime;
    }
  }
  align(4);
  if (!bin.empty()) doc["buffers"] = ordered_json::array({{{"byteLength", bin.size()}}});
  else doc.erase("buffers");

  std::string json_text = doc.dump();
  json_text.resize((json_text.size() + 3) / 4 * 4, ' ');  // the JSON chunk pads with spaces
  const uint64_t total = 12 + 8 + json_text.size() + (bin.empty() ? 0 : 8 + bin.size());
  if (total > UINT32_MAX) throw bad_input("the scene packs to {} bytes, more than a GLB holds (4 GiB)", total);
  std::vector<std::byte> out;
  out.reserve(total);
  append_u32(out, kGlbMagic);
  append_u32(out, 2);
  append_u32(out, uint32_t(total));
  append_u32(out, uint32_t(json_text.size()));
  append_u32(out, kJsonChunk);
  for (char c : json_text) out.push_back(std::byte(c));
  if (!bin.empty()) {
    append_u32(out, uint32_t(bin.size()));
    append_u32(out, kBinChunk);
    for (unsigned char c : bin) out.push_back(std::byte(c));
  }
  return out;
}

}  // namespace

std::vector<std::byte> scene_as_glb(const fs::path& scene) {
  try {
    std::vector<std::byte> bytes = read_file(scene);
    if (is_glb(bytes)) return bytes;
    return repack(scene);
  } catch (Error& e) {
    throw e.in_file(scene.string());
  }
}

}  // namespace rayfold
