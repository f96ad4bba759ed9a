#include "engine/image/cryptomatte.h"

#include <array>
#include <bit>
#include <cstring>
#include <unordered_map>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "engine/core/error.h"

namespace rayfold {
namespace {

constexpr std::string_view kPrefix = "cryptomatte/";

// The channel spellings writers use for a rank's four values: the spec's (and Blender's)
// lowercase letters, uppercase letters, and Nuke's full names.
constexpr std::array<std::array<const char*, 4>, 3> kRankChannelNames = {{
    {"r", "g", "b", "a"},
    {"R", "G", "B", "A"},
    {"red", "green", "blue", "alpha"},
}};

struct Found {
  std::string key;
  std::string layer;
};

std::vector<Found> list_cryptomattes(const ExrPart& part) {
  std::vector<Found> found;
  for (const auto& [name, value] : part.string_attributes) {
    if (!name.starts_with(kPrefix) || !name.ends_with("/name")) continue;
    const std::string key = name.substr(kPrefix.size(), name.size() - kPrefix.size() - 5);
    if (key.empty() || key.find('/') != std::string::npos) continue;
    found.push_back({key, value});
  }
  return found;
}

const std::string* attribute(const ExrPart& part, const std::string& key, std::string_view field) {
  const auto it = part.string_attributes.find(fmt::format("{}{}/{}", kPrefix, key, field));
  return it == part.string_attributes.end() ? nullptr : &it->second;
}

uint32_t parse_hex_id(const std::string& name, const nlohmann::json& value, const std::string& layer) {
  if (!value.is_string())
    throw bad_input("Cryptomatte '{}' manifest: the id of '{}' must be a hex string, not {}", layer, name,
                    value.dump());
  const std::string hex = value.get<std::string>();
  if (hex.empty() || hex.size() > 8 || hex.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos)
    throw bad_input("Cryptomatte '{}' manifest: the id of '{}' must be 8 hex digits, not '{}'", layer, name, hex);
  return static_cast<uint32_t>(std::stoul(hex, nullptr, 16));
}

// The four channels of a rank, in (id, coverage, id, coverage) order.
std::array<const ExrChannel*, 4> rank_channels(const ExrPart& part, const std::string& rank) {
  for (const auto& names : kRankChannelNames) {
    std::array<const ExrChannel*, 4> channels{};
    bool complete = true;
    for (size_t c = 0; c < 4; ++c) {
      channels[c] = part.find_channel(rank + "." + names[c]);
      complete = complete && channels[c];
    }
    if (complete) return channels;
  }
  return {};
}

}  // namespace

uint32_t murmur3_32(std::string_view bytes, uint32_t seed) {
  constexpr uint32_t c1 = 0xcc9e2d51u, c2 = 0x1b873593u;
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const size_t length = bytes.size();
  uint32_t h = seed;
  const auto mix = [&](uint32_t k) {
    k *= c1;
    k = std::rotl(k, 15);
    k *= c2;
    return k;
  };
  const size_t blocks = length / 4;
  for (size_t i = 0; i < blocks; ++i) {
    // The reference reads blocks as little-endian words; assemble them so any host agrees.
    const unsigned char* b = data + 4 * i;
    const uint32_t k = uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
    h ^= mix(k);
    h = std::rotl(h, 13);
    h = h * 5u + 0xe6546b64u;
  }
  const unsigned char* tail = data + 4 * blocks;
  uint32_t k = 0;
  switch (length & 3u) {
    case 3: k ^= uint32_t(tail[2]) << 16; [[fallthrough]];
    case 2: k ^= uint32_t(tail[1]) << 8; [[fallthrough]];
    case 1: k ^= uint32_t(tail[0]); h ^= mix(k);
  }
  h ^= static_cast<uint32_t>(length);
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h;
}

uint32_t cryptomatte_float_bits(uint32_t hash) {
  const uint32_t exponent = (hash >> 23) & 0xffu;
  return exponent == 0 || exponent == 255 ? hash ^ (1u << 23) : hash;
}

uint32_t cryptomatte_id(std::string_view name) { return cryptomatte_float_bits(murmur3_32(name)); }

bool has_cryptomatte(const ExrPart& part) { return !list_cryptomattes(part).empty(); }

Cryptomatte find_cryptomatte(const ExrPart& part) {
  const std::vector<Found> all = list_cryptomattes(part);
  if (all.empty()) throw bad_input("EXR has no Cryptomatte (no 'cryptomatte/<key>/name' attribute)");
  const Found* chosen = nullptr;
  for (const Found& f : all)
    if (f.layer.ends_with("CryptoObject")) chosen = &f;
  if (!chosen && all.size() == 1) chosen = &all[0];
  if (!chosen) {
    std::vector<std::string> layers;
    for (const Found& f : all) layers.push_back(f.layer);
    throw bad_input("EXR has Cryptomattes {} but none per object ('...CryptoObject')", fmt::join(layers, ", "));
  }

  Cryptomatte result;
  result.key = chosen->key;
  result.layer = chosen->layer;
  const std::string& layer = result.layer;
  if (const std::string* hash = attribute(part, result.key, "hash"); hash && *hash != "MurmurHash3_32")
    throw bad_input("Cryptomatte '{}' uses hash '{}'; only MurmurHash3_32 is supported", layer, *hash);
  if (const std::string* conversion = attribute(part, result.key, "conversion");
      conversion && *conversion != "uint32_to_float32")
    throw bad_input("Cryptomatte '{}' uses conversion '{}'; only uint32_to_float32 is supported", layer, *conversion);
  const std::string* manifest_text = attribute(part, result.key, "manifest");
  if (!manifest_text) {
    if (attribute(part, result.key, "manif_file"))
      throw bad_input(
          "Cryptomatte '{}' keeps its manifest in a sidecar file, which is not supported; embed it in the EXR", layer);
    throw bad_input("Cryptomatte '{}' has no manifest (attribute 'cryptomatte/{}/manifest')", layer, result.key);
  }

  nlohmann::json manifest;
  try {
    manifest = nlohmann::json::parse(*manifest_text);
  } catch (const nlohmann::json::exception& e) {
    throw bad_input("Cryptomatte '{}' manifest is not valid JSON: {}", layer, e.what());
  }
  if (!manifest.is_object()) throw bad_input("Cryptomatte '{}' manifest must be a JSON object of name: id", layer);
  for (const auto& [name, value] : manifest.items()) {
    const uint32_t hash = parse_hex_id(name, value, layer);
    // Writers differ on whether the manifest holds the raw hash or the float bits; compare and
    // match in float bits, which is what the pixels hold either way.
    const uint32_t id = cryptomatte_float_bits(hash);
    if (id != cryptomatte_id(name)) result.mismatched_names.push_back(name);
    result.manifest.emplace(name, id);
  }

  for (int rank = 0;; ++rank) {
    const std::string rank_layer = fmt::format("{}{:02}", layer, rank);
    if (!part.has_layer(rank_layer)) break;
    if (!rank_channels(part, rank_layer)[0])
      throw bad_input("Cryptomatte rank layer '{}' lacks some of its channels r, g, b, a", rank_layer);
    result.ranks.push_back(rank_layer);
  }
  if (result.ranks.empty()) throw bad_input("Cryptomatte '{}' has no rank channels ('{}00.r', ...)", layer, layer);
  return result;
}

std::vector<Image> decode_cryptomatte_coverage(const ExrPart& part, const Cryptomatte& cryptomatte,
                                               std::span<const std::string> names) {
  std::unordered_map<uint32_t, size_t> object_of_id;
  for (size_t o = 0; o < names.size(); ++o) {
    const auto it = cryptomatte.manifest.find(names[o]);
    if (it == cryptomatte.manifest.end())
      throw bad_input("Cryptomatte manifest has no object '{}'", names[o]).for_object(names[o]);
    if (const auto [other, fresh] = object_of_id.emplace(it->second, o); !fresh)
      throw bad_input("objects '{}' and '{}' have the same Cryptomatte id {:08x}", names[other->second], names[o],
                      it->second);
  }

  std::vector<std::vector<float>> coverage(names.size(),
                                           std::vector<float>(static_cast<size_t>(part.width) * part.height, 0.0f));
  for (const std::string& rank : cryptomatte.ranks) {
    const std::array<const ExrChannel*, 4> channels = rank_channels(part, rank);
    if (!channels[0]) throw bad_input("Cryptomatte rank layer '{}' lacks some of its channels r, g, b, a", rank);
    for (size_t pair = 0; pair < 2; ++pair) {
      const std::vector<float>& ids = channels[2 * pair]->pixels;
      const std::vector<float>& weights = channels[2 * pair + 1]->pixels;
      for (size_t i = 0; i < ids.size(); ++i) {
        if (weights[i] == 0.0f) continue;  // an empty slot (its id is 0 too)
        const auto it = object_of_id.find(std::bit_cast<uint32_t>(ids[i]));
        if (it != object_of_id.end()) coverage[it->second][i] += weights[i];
      }
    }
  }

  std::vector<Image> images;
  images.reserve(names.size());
  for (const std::vector<float>& values : coverage) {
    Image& image = images.emplace_back(part.width, part.height);
    for (size_t i = 0; i < values.size(); ++i) image.pixels()[i] = glm::vec4(values[i]);
  }
  return images;
}

}  // namespace rayfold
