#pragma once
// The `.rfpack` container of compiled content (docs/rfpack.md): the content info (compressed),
// the parameter space's JSON, the scene as glTF binary and one chunk of every coded level image
// back to back, each chunk checksummed and aligned so a reader can use the images in place from
// a read-only memory map.

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/codec/content.h"

namespace rayfold::codec {

// Version 2 added the unseen leaves of each block, version 3 environment maps. Readers take
// version 2 and refuse version 1 with a message to compile the content again (the work
// directory's textures encode in seconds).
constexpr uint32_t kRfpackVersion = 3;
constexpr uint32_t kOldestRfpackVersion = 2;

// What the encoder writes.
struct ContentPack {
  ContentInfo info;
  std::string space_json;                    // the space.json text, verbatim
  std::vector<uint8_t> scene_glb;            // the scene's meshes as one glTF 2.0 binary (.glb)
  std::vector<std::vector<uint8_t>> images;  // images[i] is the coded stream of info.images[i]
};

// Writes the oldest version that holds the content (2 without environment maps), atomically
// (a temporary renamed into place), so a failure never leaves a partial file.
// Refuses an inconsistent pack: check_consistency's bad-input error, or an internal error when
// the image count or the scene does not fit the info.
void write_rfpack(const std::filesystem::path& path, const ContentPack& pack);
// The size write_rfpack would write, without writing.
uint64_t rfpack_size(const ContentPack& pack);

// One entry of the chunk table, as read.
struct RfpackChunk {
  std::array<char, 4> type{};  // "INFO", "SPCE", "SCNE", "IMGS"
  uint32_t index = 0;          // 0 (reserved for chunk kinds that repeat)
  uint64_t offset = 0, size = 0;
  uint64_t checksum = 0;  // XXH64, seed 0, of the chunk's bytes
};

// An open `.rfpack`: a read-only memory map, fully verified by open(). Move-only; the spans it
// hands out live as long as it does. The file must not be modified in place while open
// (writers replace files by renaming, which is safe).
class Rfpack {
 public:
  // Throws a one-line bad-input Error naming the file on any problem; never reads out of bounds.
  static Rfpack open(const std::filesystem::path& path);

  Rfpack(Rfpack&& other) noexcept;
  Rfpack& operator=(Rfpack&& other) noexcept;
  Rfpack(const Rfpack&) = delete;
  Rfpack& operator=(const Rfpack&) = delete;
  ~Rfpack();

  const std::filesystem::path& path() const { return path_; }
  const ContentInfo& info() const { return info_; }
  uint32_t version() const { return version_; }
  std::string_view space_json() const;
  std::span<const uint8_t> scene_glb() const;
  size_t image_count() const { return images_.size(); }
  std::span<const uint8_t> image(size_t i) const;  // in place in the map (empty: a zero image)
  size_t image_bytes(size_t i) const { return image(i).size(); }
  size_t file_size() const { return size_; }
  std::span<const RfpackChunk> chunks() const { return chunks_; }  // in table order

 private:
  Rfpack() = default;
  void load();  // maps path_ and verifies everything; throws without the file context
  std::span<const uint8_t> bytes(const RfpackChunk& c) const { return {map_ + c.offset, size_t(c.size)}; }
  void unmap();

  std::filesystem::path path_;
  const uint8_t* map_ = nullptr;
  size_t size_ = 0;
  uint32_t version_ = 0;
  ContentInfo info_;
  std::vector<RfpackChunk> chunks_;
  size_t space_ = 0, scene_ = 0;                  // indices into chunks_
  std::vector<std::span<const uint8_t>> images_;  // image i in its pyramid's chunk
};

// Coded bytes by what they code, for `rayfold-compile inspect`. Image bytes are the coded
// streams' sizes; per_level is indexed by pyramid level counted from the top (0 = the block averages).
struct PackSizes {
  uint64_t file = 0;
  uint64_t info = 0, space = 0, scene = 0, images = 0;  // chunk payloads
  uint64_t overhead = 0;                                // header, chunk table, alignment padding
  std::vector<uint64_t> per_object;                     // by ContentInfo::objects index
  std::array<uint64_t, kLayerCount> per_layer{};
  std::vector<uint64_t> per_level;
  std::array<uint64_t, 3> per_codec{};  // by LevelCodec value (index 0 unused)
};
PackSizes pack_sizes(const Rfpack& pack);

// A few human-readable lines: the sizes above and the chunk table's shape.
std::string describe(const Rfpack& pack);

}  // namespace rayfold::codec
