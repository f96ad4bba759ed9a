// The `.rfpack` writer and memory-mapped reader; the byte layout is docs/rfpack.md's.

#include "engine/codec/rfpack.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>
#include <zstd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <utility>

#include "engine/core/error.h"
#include "engine/core/file_io.h"

namespace rayfold::codec {
namespace fs = std::filesystem;

namespace {

// 0x89 catches 7-bit transfers, CR LF catches line-ending conversion either way, ^Z stops DOS `type`.
constexpr std::array<uint8_t, 8> kMagic{0x89, 'R', 'F', 'P', 'K', '\r', '\n', 0x1A};
constexpr size_t kHeaderSize = 64;
constexpr size_t kHeaderChecksumOffset = 56;
constexpr size_t kEntrySize = 32;
constexpr uint64_t kAlignment = 8;  // chunk offsets: enough for in-place u64 reads; images are entropy-coded bytes

constexpr std::array<char, 4> kInfo{'I', 'N', 'F', 'O'};
constexpr std::array<char, 4> kSpace{'S', 'P', 'C', 'E'};
constexpr std::array<char, 4> kScene{'S', 'C', 'N', 'E'};
constexpr std::array<char, 4> kImage{'I', 'M', 'G', 'S'};  // every coded level image, back to back

uint64_t align_up(uint64_t v) { return (v + kAlignment - 1) / kAlignment * kAlignment; }
uint64_t xxh64(const uint8_t* p, size_t n) { return XXH64(p, n, 0); }

uint32_t load_u32(const uint8_t* p) {
  return uint32_t{p[0]} | uint32_t{p[1]} << 8 | uint32_t{p[2]} << 16 | uint32_t{p[3]} << 24;
}
uint64_t load_u64(const uint8_t* p) { return uint64_t{load_u32(p)} | uint64_t{load_u32(p + 4)} << 32; }
void store_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = uint8_t(v >> (8 * i));
}
void store_u64(uint8_t* p, uint64_t v) {
  store_u32(p, uint32_t(v));
  store_u32(p + 4, uint32_t(v >> 32));
}

std::string printable(const std::array<char, 4>& type) {
  std::string s(type.begin(), type.end());
  for (char& c : s)
    if (c < 0x20 || c > 0x7e) c = '?';
  return s;
}

// ---- ContentInfo, little-endian binary (docs/rfpack.md, "INFO") ----

uint8_t filter_code(gpu::FilterMode m) {
  switch (m) {
    case gpu::FilterMode::Nearest: return 0;
    case gpu::FilterMode::Bilinear: return 1;
    case gpu::FilterMode::Trilinear: return 2;
    case gpu::FilterMode::Anisotropic: return 3;
  }
  throw internal_error("unknown filter mode {}", static_cast<int>(m));
}

class InfoWriter {
 public:
  void u8(uint8_t v) { bytes_.push_back(v); }
  void u32(uint32_t v) {
    uint8_t b[4];
    store_u32(b, v);
    bytes_.insert(bytes_.end(), b, b + 4);
  }
  void f32(float v) { u32(std::bit_cast<uint32_t>(v)); }  // the bits, so every float round-trips
  void varint(uint64_t v) {                               // LEB128: image sizes, most of them a byte or two
    do {
      bytes_.push_back(uint8_t((v & 0x7f) | (v >= 0x80 ? 0x80 : 0)));
      v >>= 7;
    } while (v);
  }
  void count(size_t n) {
    if (n > UINT32_MAX) throw internal_error(".rfpack: a content list of {} entries is too long", n);
    u32(uint32_t(n));
  }
  void text(const std::string& s) {
    count(s.size());
    bytes_.insert(bytes_.end(), s.begin(), s.end());
  }
  std::vector<uint8_t> take() { return std::move(bytes_); }

 private:
  std::vector<uint8_t> bytes_;
};

// The oldest version that holds the content, so content without environment maps is still
// what version-2 readers read, byte for byte.
uint32_t version_for(const ContentInfo& info) {
  const bool maps =
      std::any_of(info.blocks.begin(), info.blocks.end(), [](const ObjectBlock& b) { return b.is_environment_map(); });
  return maps ? 3 : 2;
}

std::vector<uint8_t> encode_info(const ContentInfo& info, std::span<const std::vector<uint8_t>> images,
                                 uint32_t version) {
  InfoWriter w;
  w.u32(info.frame_width);
  w.u32(info.frame_height);
  w.count(info.samples.size());
  for (uint32_t s : info.samples) w.u32(s);
  w.f32(info.gamma);
  w.u8(filter_code(info.filter));
  w.count(info.objects.size());
  for (const std::string& name : info.objects) w.text(name);
  w.count(info.blocks.size());
  for (const ObjectBlock& b : info.blocks) {
    w.u32(b.object);
    w.count(b.first.size());
    for (uint32_t v : b.first) w.u32(v);
    w.count(b.count.size());
    for (uint32_t v : b.count) w.u32(v);
    const BlockChart& c = b.chart;
    w.u32(c.width);
    w.u32(c.height);
    w.u32(c.used_width);
    w.u32(c.used_height);
    const gpu::ChartMapping& map = c.mapping;
    for (int row = 0; row < 2; ++row)  // row-major 2×3
      for (int col = 0; col < 3; ++col) w.f32(map.uv_to_texture[col][row]);
    w.u8(uint8_t(map.cut_u) | uint8_t(map.cut_v) << 1 | uint8_t(map.wraps_u) << 2 | uint8_t(map.wraps_v) << 3);
    w.f32(map.cut.x);
    w.f32(map.cut.y);
    w.count(b.unseen.size());
    for (uint32_t v : b.unseen) w.u32(v);
    for (size_t l = 0; l < (version >= 3 ? size_t(kLayerCount) : 2); ++l) {
      const LayerPyramid& layer = b.layers[l];
      w.count(layer.levels.size());
      for (const PyramidLevel& level : layer.levels) {
        w.count(level.shift.size());
        for (uint8_t s : level.shift) w.u8(s);
        w.u32(level.first_image);
      }
    }
    if (version < 3) continue;
    const EnvironmentChart& e = b.environment;
    w.u8(uint8_t(b.is_environment_map()) | uint8_t(e.split_hull) << 1);
    if (!b.is_environment_map()) continue;
    w.u32(e.face_size);
    w.count(e.impostors.size());
    for (const MapImpostor& i : e.impostors) {
      w.u8(i.shape);
      for (const glm::vec3& v : {i.center, i.half_extent, i.origin})
        for (int k = 0; k < 3; ++k) w.f32(v[k]);
    }
  }
  // Per image only its codec and size: size, block, layer and level follow from the pyramids.
  w.count(info.images.size());
  for (size_t i = 0; i < info.images.size(); ++i) {
    w.u8(static_cast<uint8_t>(info.images[i].codec));
    w.varint(images[i].size());
  }
  // Compressed: at hundreds to one a space's images are tens of kilobytes, and the image table
  // (mostly zero sizes of dropped detail images) and the block list are repetitive.
  const std::vector<uint8_t> raw = w.take();
  std::vector<uint8_t> packed(ZSTD_compressBound(raw.size()));
  const size_t n = ZSTD_compress(packed.data(), packed.size(), raw.data(), raw.size(), 19);
  if (ZSTD_isError(n)) throw internal_error(".rfpack: compressing the content info failed: {}", ZSTD_getErrorName(n));
  packed.resize(n);
  return packed;
}

// Every read is bounds-checked, and every list length is checked against the bytes left before
// anything is allocated, so a corrupt length can neither overrun the chunk nor exhaust memory.
class InfoReader {
 public:
  explicit InfoReader(std::span<const uint8_t> bytes) : bytes_(bytes) {}
  uint8_t u8() { return *take(1); }
  uint32_t u32() { return load_u32(take(4)); }
  float f32() { return std::bit_cast<float>(u32()); }
  uint64_t varint() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      const uint8_t b = u8();
      v |= uint64_t{b & 0x7fu} << shift;
      if (!(b & 0x80)) return v;
    }
    throw bad_input("content info: an image size runs past 10 bytes");
  }
  // A list length whose entries, at least min_bytes each, must fit in what is left.
  uint32_t count(size_t min_bytes, const char* what) {
    const uint32_t n = u32();
    if (n > (bytes_.size() - pos_) / min_bytes)
      throw bad_input("content info: {} {} cannot fit in the {} bytes left of its chunk", n, what,
                      bytes_.size() - pos_);
    return n;
  }
  std::string text() {
    const uint32_t n = count(1, "name bytes");
    const uint8_t* p = take(n);
    return std::string(reinterpret_cast<const char*>(p), n);
  }
  size_t left() const { return bytes_.size() - pos_; }

 private:
  const uint8_t* take(size_t n) {
    if (n > bytes_.size() - pos_)
      throw bad_input("content info is truncated: it needs {} more bytes at byte {} of {}", n, pos_, bytes_.size());
    const uint8_t* p = bytes_.data() + pos_;
    pos_ += n;
    return p;
  }
  std::span<const uint8_t> bytes_;
  size_t pos_ = 0;
};

// Cells of a pyramid level, saturating at `limit` (more is out of range anyway).
uint64_t level_cells(const std::vector<uint32_t>& count, const std::vector<uint8_t>& shift, uint64_t limit) {
  if (shift.size() != count.size())
    throw bad_input("content info: a level has {} shifts for {} dimensions", shift.size(), count.size());
  uint64_t cells = 1;
  for (size_t d = 0; d < count.size(); ++d) {
    if (shift[d] > 32) throw bad_input("content info: a level shift of {} is absurd", shift[d]);
    cells = std::min<uint64_t>(cells * ((uint64_t{count[d]} + (uint64_t{1} << shift[d]) - 1) >> shift[d]), limit);
  }
  return cells;
}

// Smallest encodings of a list entry, for InfoReader::count.
constexpr size_t kMinBlockBytes = 4 + 4 + 4 + 16 + 24 + 1 + 8 + 4 * 2;  // version 2's, the smaller
constexpr size_t kMinImpostorBytes = 1 + 36;
constexpr size_t kMinLevelBytes = 8;
constexpr size_t kMinImageBytes = 2;

// Version 2 had the two texture pyramids per block and no environment maps.
ContentInfo decode_info(std::span<const uint8_t> bytes, uint32_t version, std::vector<uint64_t>& image_sizes) {
  // The chunk is one zstd frame whose header states the decoded size; a size past what so
  // small an input can expand to (or past 1 GiB) is refused before anything is allocated.
  const unsigned long long decoded = ZSTD_getFrameContentSize(bytes.data(), bytes.size());
  if (decoded == ZSTD_CONTENTSIZE_ERROR || decoded == ZSTD_CONTENTSIZE_UNKNOWN)
    throw bad_input("content info is not a zstd frame with its size");
  if (decoded > (uint64_t{1} << 30) || decoded > 4096 * uint64_t(bytes.size()) + 4096)
    throw bad_input("content info claims {} bytes from a {}-byte frame", decoded, bytes.size());
  std::vector<uint8_t> raw(decoded);
  const size_t got = ZSTD_decompress(raw.data(), raw.size(), bytes.data(), bytes.size());
  if (ZSTD_isError(got) || got != decoded)
    throw bad_input("content info does not decompress: {}", ZSTD_isError(got) ? ZSTD_getErrorName(got) : "short frame");
  InfoReader r(raw);
  ContentInfo info;
  info.frame_width = r.u32();
  info.frame_height = r.u32();
  info.samples.resize(r.count(4, "dimensions"));
  for (uint32_t& s : info.samples) s = r.u32();
  info.gamma = r.f32();
  const uint8_t filter = r.u8();
  if (filter > 3) throw bad_input("content info: unknown filter code {}", filter);
  constexpr gpu::FilterMode kFilters[] = {gpu::FilterMode::Nearest, gpu::FilterMode::Bilinear,
                                          gpu::FilterMode::Trilinear, gpu::FilterMode::Anisotropic};
  info.filter = kFilters[filter];
  info.objects.resize(r.count(4, "objects"));
  for (std::string& name : info.objects) name = r.text();
  info.blocks.resize(r.count(kMinBlockBytes, "blocks"));
  for (ObjectBlock& b : info.blocks) {
    b.object = r.u32();
    b.first.resize(r.count(4, "block coordinates"));
    for (uint32_t& v : b.first) v = r.u32();
    b.count.resize(r.count(4, "block counts"));
    for (uint32_t& v : b.count) v = r.u32();
    BlockChart& c = b.chart;
    c.width = r.u32();
    c.height = r.u32();
    c.used_width = r.u32();
    c.used_height = r.u32();
    gpu::ChartMapping& map = c.mapping;
    for (int row = 0; row < 2; ++row)  // row-major 2×3
      for (int col = 0; col < 3; ++col) map.uv_to_texture[col][row] = r.f32();
    const uint8_t flags = r.u8();
    if (flags > 15) throw bad_input("content info: unknown chart flags {:#x}", flags);
    map.cut_u = flags & 1;
    map.cut_v = flags & 2;
    map.wraps_u = flags & 4;
    map.wraps_v = flags & 8;
    map.cut.x = r.f32();
    map.cut.y = r.f32();
    b.unseen.resize(r.count(4, "unseen leaves"));
    for (uint32_t& v : b.unseen) v = r.u32();
    for (size_t l = 0; l < (version >= 3 ? size_t(kLayerCount) : 2); ++l) {
      LayerPyramid& layer = b.layers[l];
      layer.levels.resize(r.count(kMinLevelBytes, "pyramid levels"));
      for (PyramidLevel& level : layer.levels) {
        level.shift.resize(r.count(1, "shifts"));
        for (uint8_t& s : level.shift) s = r.u8();
        level.first_image = r.u32();
      }
    }
    if (version < 3) continue;
    const uint8_t environment = r.u8();
    if (environment > 3) throw bad_input("content info: unknown environment flags {:#x}", environment);
    EnvironmentChart& e = b.environment;
    e.split_hull = environment & 2;
    if (!(environment & 1)) continue;
    e.face_size = r.u32();
    if (e.face_size == 0) throw bad_input("content info: an environment map of faces 0 texels wide");
    e.impostors.resize(r.count(kMinImpostorBytes, "impostors"));
    for (MapImpostor& i : e.impostors) {
      i.shape = r.u8();
      for (glm::vec3* v : {&i.center, &i.half_extent, &i.origin})
        for (int k = 0; k < 3; ++k) (*v)[k] = r.f32();
    }
  }
  info.images.resize(r.count(kMinImageBytes, "images"));
  image_sizes.resize(info.images.size());
  for (size_t i = 0; i < info.images.size(); ++i) {
    const uint8_t codec = r.u8();
    if (codec != uint8_t(LevelCodec::Dct) && codec != uint8_t(LevelCodec::Wavelet))
      throw bad_input("content info: unknown level codec {}", codec);
    info.images[i].codec = LevelCodec(codec);
    image_sizes[i] = r.varint();
  }
  if (r.left() != 0) throw bad_input("content info has {} bytes after its end", r.left());
  // What each image is follows from the one pyramid cell that names it.
  std::vector<bool> named(info.images.size(), false);
  for (size_t b = 0; b < info.blocks.size(); ++b)
    for (size_t l = 0; l < kLayerCount; ++l)
      for (size_t k = 0; k < info.blocks[b].layers[l].levels.size(); ++k) {
        const PyramidLevel& level = info.blocks[b].layers[l].levels[k];
        const uint64_t cells = level_cells(info.blocks[b].count, level.shift, info.images.size() + 1);
        for (uint64_t c = 0; c < cells; ++c) {
          const uint64_t i = uint64_t{level.first_image} + c;
          if (i >= info.images.size())
            throw bad_input("content info: block {} {} level {} names image {} of {}", b, to_string(Layer(l)), k, i,
                            info.images.size());
          if (named[i]) throw bad_input("content info: image {} belongs to two pyramid cells", i);
          named[i] = true;
          ImageEntry& e = info.images[i];
          e.width = info.blocks[b].chart.width;  // environment maps: the atlas's
          e.height = info.blocks[b].chart.height;
          e.block = uint32_t(b);
          e.layer = Layer(l);
          e.level = uint32_t(k);
        }
      }
  for (size_t i = 0; i < named.size(); ++i)
    if (!named[i]) throw bad_input("content info: image {} belongs to no pyramid", i);
  return info;
}

// The scene chunk must at least be a glTF binary whose header length is the chunk's.
bool is_glb(std::span<const uint8_t> b) {
  return b.size() >= 12 && std::memcmp(b.data(), "glTF", 4) == 0 && load_u32(b.data() + 4) == 2 &&
         load_u32(b.data() + 8) == b.size();
}

struct FileCloser {
  int fd;
  ~FileCloser() { ::close(fd); }
};

}  // namespace

// ---- writer ----

namespace {

// The bytes a pack is written as: header and table, and the chunks at their offsets.
struct PackLayout {
  struct Piece {
    std::array<char, 4> type;
    uint32_t index;
    std::span<const uint8_t> bytes;
  };
  std::vector<uint8_t> info;
  std::vector<uint8_t> images;
  std::vector<Piece> pieces;
  std::vector<uint8_t> head;
  std::vector<uint64_t> offsets;
  uint64_t end = 0;
  uint32_t version = kRfpackVersion;

  explicit PackLayout(const ContentPack& pack);
  PackLayout(const PackLayout&) = delete;  // pieces point into the members
};

PackLayout::PackLayout(const ContentPack& pack) {
  check_consistency(pack.info);
  if (pack.images.size() != pack.info.images.size())
    throw internal_error(".rfpack: {} coded images for the {} the content info lists", pack.images.size(),
                         pack.info.images.size());
  if (!is_glb(pack.scene_glb)) throw internal_error(".rfpack: the scene is not a glTF binary (.glb)");
  version = version_for(pack.info);
  info = encode_info(pack.info, pack.images, version);
  // The images in index order, each where the sizes before it in INFO put it.
  for (const std::vector<uint8_t>& image : pack.images) images.insert(images.end(), image.begin(), image.end());
  pieces.push_back({kInfo, 0, info});
  pieces.push_back({kSpace, 0, {reinterpret_cast<const uint8_t*>(pack.space_json.data()), pack.space_json.size()}});
  pieces.push_back({kScene, 0, pack.scene_glb});
  pieces.push_back({kImage, 0, images});

  // Header, then the table, then the chunks in table order, each at the next aligned offset.
  head.assign(kHeaderSize + kEntrySize * pieces.size(), 0);
  offsets.resize(pieces.size());
  end = head.size();
  for (size_t i = 0; i < pieces.size(); ++i) {
    offsets[i] = align_up(end);
    end = offsets[i] + pieces[i].bytes.size();
    uint8_t* e = head.data() + kHeaderSize + kEntrySize * i;
    std::memcpy(e, pieces[i].type.data(), 4);
    store_u32(e + 4, pieces[i].index);
    store_u64(e + 8, offsets[i]);
    store_u64(e + 16, pieces[i].bytes.size());
    store_u64(e + 24, xxh64(pieces[i].bytes.data(), pieces[i].bytes.size()));
  }
  std::memcpy(head.data(), kMagic.data(), kMagic.size());
  store_u32(head.data() + 8, version);
  store_u32(head.data() + 12, kHeaderSize);
  store_u64(head.data() + 16, end);
  store_u64(head.data() + 24, kHeaderSize);
  store_u32(head.data() + 32, uint32_t(pieces.size()));
  store_u64(head.data() + 40, xxh64(head.data() + kHeaderSize, kEntrySize * pieces.size()));
  store_u64(head.data() + kHeaderChecksumOffset, xxh64(head.data(), kHeaderChecksumOffset));
}

}  // namespace

uint64_t rfpack_size(const ContentPack& pack) { return PackLayout(pack).end; }

void write_rfpack(const fs::path& path, const ContentPack& pack) {
  const PackLayout layout(pack);
  const auto& head = layout.head;
  const auto& pieces = layout.pieces;
  const auto& offsets = layout.offsets;
  AtomicOutput out(path);
  {
    std::ofstream file(out.temp_path(), std::ios::binary | std::ios::trunc);
    if (!file) throw internal_error("cannot open for writing: {}", std::strerror(errno)).in_file(path.string());
    file.write(reinterpret_cast<const char*>(head.data()), std::streamsize(head.size()));
    uint64_t at = head.size();
    static constexpr char kZeros[kAlignment] = {};
    for (size_t i = 0; i < pieces.size(); ++i) {
      file.write(kZeros, std::streamsize(offsets[i] - at));
      file.write(reinterpret_cast<const char*>(pieces[i].bytes.data()), std::streamsize(pieces[i].bytes.size()));
      at = offsets[i] + pieces[i].bytes.size();
    }
    file.flush();
    if (!file) throw internal_error("write failed: {}", std::strerror(errno)).in_file(path.string());
  }
  out.commit();
}

// ---- reader ----

namespace {

// The file mapped read-only; an empty file maps nothing and leaves `data` null.
struct FileMapping {
  const uint8_t* data = nullptr;
  size_t size = 0;
};

FileMapping map_file(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw bad_input("cannot open .rfpack: {}", std::strerror(errno));
  FileCloser closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw bad_input("cannot stat .rfpack: {}", std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw bad_input("not a regular file");
  FileMapping mapping;
  if (st.st_size > 0) {
    void* m = ::mmap(nullptr, size_t(st.st_size), PROT_READ, MAP_PRIVATE, fd, 0);
    if (m == MAP_FAILED) throw bad_input("cannot map .rfpack: {}", std::strerror(errno));
    mapping.data = static_cast<const uint8_t*>(m);
    mapping.size = size_t(st.st_size);
  }
  return mapping;
}

// Where the header puts the chunk table, and the table's checksum.
struct ChunkTablePlace {
  uint64_t offset = 0;
  uint32_t count = 0;
  uint64_t checksum = 0;
};

// Magic first (is it ours at all?), then the version (a newer layout may differ), then the
// header's own checksum and fields, then the file's size against the one it states.
ChunkTablePlace check_header(std::span<const uint8_t> file) {
  const uint8_t* h = file.data();
  const size_t magic_bytes = std::min(file.size(), kMagic.size());
  if (magic_bytes > 0 && std::memcmp(h, kMagic.data(), magic_bytes) != 0)
    throw bad_input("not an .rfpack file (bad magic bytes; a text-mode transfer also causes this)");
  if (file.size() < kHeaderSize)
    throw bad_input("truncated: {} bytes, shorter than the {}-byte header", file.size(), kHeaderSize);
  const uint32_t version = load_u32(h + 8);
  if (version > kRfpackVersion)
    throw bad_input(".rfpack version {} is newer than this build reads ({})", version, kRfpackVersion);
  if (version < kOldestRfpackVersion)
    throw bad_input(".rfpack version {} is older than this build reads ({}): run `rayfold-compile encode` again",
                    version, kOldestRfpackVersion);
  if (xxh64(h, kHeaderChecksumOffset) != load_u64(h + kHeaderChecksumOffset))
    throw bad_input("the .rfpack header fails its checksum");
  if (load_u32(h + 12) != kHeaderSize || load_u32(h + 36) != 0 || load_u64(h + 48) != 0)
    throw bad_input("the .rfpack header has a wrong size or nonzero reserved fields");
  const uint64_t declared = load_u64(h + 16);
  if (declared > file.size()) throw bad_input("truncated: {} bytes, the header says {}", file.size(), declared);
  if (declared < file.size())
    throw bad_input("{} bytes after the end the header states ({} bytes)", file.size() - declared, declared);
  return {.offset = load_u64(h + 24), .count = load_u32(h + 32), .checksum = load_u64(h + 40)};
}

// Bounds before allocation, then the table's checksum, then each entry's bounds and alignment.
std::vector<RfpackChunk> read_chunk_table(std::span<const uint8_t> file, const ChunkTablePlace& place) {
  const size_t size = file.size();
  if (place.offset > size || place.count > (size - place.offset) / kEntrySize)
    throw bad_input("the chunk table ({} entries at byte {}) ends past the file's {} bytes", place.count, place.offset,
                    size);
  const uint8_t* table = file.data() + place.offset;
  if (xxh64(table, size_t{place.count} * kEntrySize) != place.checksum)
    throw bad_input("the chunk table fails its checksum");
  std::vector<RfpackChunk> chunks(place.count);
  for (uint32_t i = 0; i < place.count; ++i) {
    const uint8_t* e = table + size_t{i} * kEntrySize;
    RfpackChunk& c = chunks[i];
    std::memcpy(c.type.data(), e, 4);
    c.index = load_u32(e + 4);
    c.offset = load_u64(e + 8);
    c.size = load_u64(e + 16);
    c.checksum = load_u64(e + 24);
    if (c.offset > size || c.size > size - c.offset)
      throw bad_input("chunk {} ({}) at byte {}, {} bytes long, ends past the file's {} bytes", i, printable(c.type),
                      c.offset, c.size, size);
    if (c.offset % kAlignment != 0)
      throw bad_input("chunk {} ({}) at byte {} is not {}-byte aligned", i, printable(c.type), c.offset, kAlignment);
  }
  return chunks;
}

// Every byte belongs to the header, the table or one chunk, or is zero padding, so no
// corruption goes unseen by a checksum or this check.
void check_regions(std::span<const uint8_t> file, const ChunkTablePlace& place, std::span<const RfpackChunk> chunks) {
  struct Region {
    uint64_t begin, end;
    int64_t chunk;  // -1 header, -2 table
  };
  const uint32_t count = place.count;
  std::vector<Region> regions{{0, kHeaderSize, -1}, {place.offset, place.offset + uint64_t{count} * kEntrySize, -2}};
  for (uint32_t i = 0; i < count; ++i) regions.push_back({chunks[i].offset, chunks[i].offset + chunks[i].size, i});
  std::sort(regions.begin(), regions.end(),
            [](const Region& a, const Region& b) { return a.begin != b.begin ? a.begin < b.begin : a.end < b.end; });
  auto name = [&](int64_t r) {
    return r == -1   ? std::string("the header")
           : r == -2 ? std::string("the chunk table")
                     : fmt::format("chunk {} ({})", r, printable(chunks[r].type));
  };
  uint64_t at = 0;
  int64_t previous = -1;
  for (const Region& r : regions) {
    if (r.begin < at) throw bad_input("{} overlaps {}", name(r.chunk), name(previous));
    for (uint64_t p = at; p < r.begin; ++p)
      if (file[p] != 0) throw bad_input("padding byte {} is not zero", p);
    at = r.end;
    previous = r.chunk;
  }
  for (uint64_t p = at; p < file.size(); ++p)
    if (file[p] != 0) throw bad_input("padding byte {} is not zero", p);
}

void check_chunk_checksums(std::span<const uint8_t> file, std::span<const RfpackChunk> chunks) {
  for (size_t i = 0; i < chunks.size(); ++i)
    if (xxh64(file.data() + chunks[i].offset, chunks[i].size) != chunks[i].checksum)
      throw bad_input("chunk {} ({}) fails its checksum", i, printable(chunks[i].type));
}

// Indices into the chunk table of the chunks a pack must hold.
struct RequiredChunks {
  size_t info, space, scene, images;
};

// INFO, SPCE, SCNE and IMGS once each, and nothing else.
RequiredChunks find_required_chunks(std::span<const RfpackChunk> chunks) {
  constexpr size_t kNone = SIZE_MAX;
  RequiredChunks found{kNone, kNone, kNone, kNone};
  for (size_t i = 0; i < chunks.size(); ++i) {
    const RfpackChunk& c = chunks[i];
    size_t* slot = c.type == kInfo    ? &found.info
                   : c.type == kSpace ? &found.space
                   : c.type == kScene ? &found.scene
                   : c.type == kImage ? &found.images
                                      : nullptr;
    if (!slot) throw bad_input("chunk {} has unknown type '{}'", i, printable(c.type));
    if (c.index != 0) throw bad_input("chunk {} ({}) has index {}, not 0", i, printable(c.type), c.index);
    if (*slot != kNone) throw bad_input("chunk {} ({}) repeats chunk {}", i, printable(c.type), *slot);
    *slot = i;
  }
  if (found.info == kNone) throw bad_input("no content info chunk (INFO)");
  if (found.space == kNone) throw bad_input("no parameter space chunk (SPCE)");
  if (found.scene == kNone) throw bad_input("no scene chunk (SCNE)");
  if (found.images == kNone) throw bad_input("no image chunk (IMGS)");
  return found;
}

// Each image lies where the sizes before it put it; together they fill the chunk exactly.
std::vector<std::span<const uint8_t>> split_images(std::span<const uint8_t> chunk, const std::vector<uint64_t>& sizes) {
  std::vector<std::span<const uint8_t>> images(sizes.size());
  uint64_t offset = 0;
  for (size_t i = 0; i < sizes.size(); ++i) {
    if (sizes[i] > chunk.size() - offset)
      throw bad_input("the image chunk (IMGS) holds {} bytes, its {} images need more", chunk.size(), sizes.size());
    images[i] = chunk.subspan(offset, sizes[i]);
    offset += sizes[i];
  }
  if (offset != chunk.size())
    throw bad_input("the image chunk (IMGS) holds {} bytes, its {} images {}", chunk.size(), sizes.size(), offset);
  return images;
}

}  // namespace

Rfpack Rfpack::open(const fs::path& path) {
  Rfpack pack;
  pack.path_ = path;
  try {
    pack.load();
  } catch (Error& e) {
    e.in_file(path.string());
    throw;
  }
  return pack;
}

// Each step checks what the next one relies on, so the first problem found is reported.
void Rfpack::load() {
  const FileMapping mapping = map_file(path_);
  map_ = mapping.data;  // from here the destructor unmaps it, whatever throws
  size_ = mapping.size;
  const std::span<const uint8_t> file(map_, size_);
  const ChunkTablePlace table = check_header(file);
  chunks_ = read_chunk_table(file, table);
  check_regions(file, table, chunks_);
  check_chunk_checksums(file, chunks_);
  const RequiredChunks required = find_required_chunks(chunks_);
  space_ = required.space;
  scene_ = required.scene;

  std::vector<uint64_t> sizes;
  version_ = load_u32(map_ + 8);
  info_ = decode_info(bytes(chunks_[required.info]), version_, sizes);
  check_consistency(info_);
  images_ = split_images(bytes(chunks_[required.images]), sizes);
  if (!is_glb(scene_glb())) throw bad_input("the scene chunk (SCNE) is not a glTF binary (.glb)");
}

Rfpack::Rfpack(Rfpack&& other) noexcept
    : path_(std::move(other.path_)),
      map_(std::exchange(other.map_, nullptr)),
      size_(std::exchange(other.size_, 0)),
      version_(other.version_),
      info_(std::move(other.info_)),
      chunks_(std::move(other.chunks_)),
      space_(other.space_),
      scene_(other.scene_),
      images_(std::move(other.images_)) {}

Rfpack& Rfpack::operator=(Rfpack&& other) noexcept {
  if (this != &other) {
    unmap();
    path_ = std::move(other.path_);
    map_ = std::exchange(other.map_, nullptr);
    size_ = std::exchange(other.size_, 0);
    version_ = other.version_;
    info_ = std::move(other.info_);
    chunks_ = std::move(other.chunks_);
    space_ = other.space_;
    scene_ = other.scene_;
    images_ = std::move(other.images_);
  }
  return *this;
}

Rfpack::~Rfpack() { unmap(); }

void Rfpack::unmap() {
  if (map_) ::munmap(const_cast<uint8_t*>(map_), size_);
  map_ = nullptr;
  size_ = 0;
}

std::string_view Rfpack::space_json() const {
  const auto b = bytes(chunks_.at(space_));
  return {reinterpret_cast<const char*>(b.data()), b.size()};
}

std::span<const uint8_t> Rfpack::scene_glb() const { return bytes(chunks_.at(scene_)); }

std::span<const uint8_t> Rfpack::image(size_t i) const {
  if (i >= images_.size()) throw internal_error("image {} of an .rfpack holding {}", i, images_.size());
  return images_[i];
}

// ---- inspection ----

PackSizes pack_sizes(const Rfpack& pack) {
  const ContentInfo& info = pack.info();
  PackSizes s;
  s.file = pack.file_size();
  for (const RfpackChunk& c : pack.chunks()) {
    if (c.type == kInfo) s.info += c.size;
    if (c.type == kSpace) s.space += c.size;
    if (c.type == kScene) s.scene += c.size;
    if (c.type == kImage) s.images += c.size;
  }
  s.overhead = s.file - s.info - s.space - s.scene - s.images;
  s.per_object.assign(info.objects.size(), 0);
  for (size_t i = 0; i < info.images.size(); ++i) {
    const ImageEntry& e = info.images[i];
    const uint64_t n = pack.image_bytes(i);
    s.per_object[info.blocks[e.block].object] += n;
    s.per_layer[static_cast<size_t>(e.layer)] += n;
    if (s.per_level.size() <= e.level) s.per_level.resize(e.level + 1, 0);
    s.per_level[e.level] += n;
    s.per_codec[static_cast<size_t>(e.codec)] += n;
  }
  return s;
}

std::string describe(const Rfpack& pack) {
  const PackSizes s = pack_sizes(pack);
  const ContentInfo& info = pack.info();
  std::string out = fmt::format(
      ".rfpack version {}: {} bytes, {} chunks; images {} ({} images), scene {}, space {}, info {}, overhead {}\n",
      pack.version(), s.file, pack.chunks().size(), s.images, info.images.size(), s.scene, s.space, s.info, s.overhead);
  out += fmt::format("content: {}x{} frames, samples", info.frame_width, info.frame_height);
  for (uint32_t n : info.samples) out += fmt::format(" {}", n);
  out += fmt::format(", gamma {}, filter {}, {} objects, {} blocks\n", info.gamma, gpu::to_string(info.filter),
                     info.objects.size(), info.blocks.size());
  out += fmt::format("layers: diffuse {}, specular {}, local maps {}, distant maps {}\n", s.per_layer[0],
                     s.per_layer[1], s.per_layer[2], s.per_layer[3]);
  out += fmt::format("codecs: dct {}, wavelet {}\n", s.per_codec[size_t(LevelCodec::Dct)],
                     s.per_codec[size_t(LevelCodec::Wavelet)]);
  out += "levels (from the top):";
  for (size_t k = 0; k < s.per_level.size(); ++k) out += fmt::format(" {}: {}", k, s.per_level[k]);
  out += "\nobjects:";
  for (size_t o = 0; o < s.per_object.size(); ++o) out += fmt::format(" {} {}", info.objects[o], s.per_object[o]);
  out += "\n";
  return out;
}

}  // namespace rayfold::codec
