#include "engine/image/exr_mipmap.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfTileDescription.h>
#include <OpenEXR/ImfTiledInputPart.h>
#include <OpenEXR/ImfTiledOutputFile.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <new>
#include <string_view>

#include <fmt/format.h>

#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/image/exr.h"

namespace rayfold {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kAttributePrefix = "rayfold/";
// Square tiles of 64 texels: small levels fit one tile, large ones read back in cache-sized pieces.
constexpr int kTileSize = 64;
// A corrupt header can claim any size; as in exr.cpp, absurd ones are a clean BadInput.
constexpr int64_t kMaxLevelPixels = int64_t{1} << 28;

constexpr const char* kChannels[] = {"R", "G", "B", "A"};

int level_size(int size, size_t level) { return std::max(1, size >> level); }

// Levels of a ROUND_DOWN chain from w×h down to 1×1: floor(log2(max(w, h))) + 1.
size_t chain_length(int width, int height) {
  size_t levels = 1;
  for (int size = std::max(width, height); size > 1; size >>= 1) ++levels;
  return levels;
}

// The first non-finite value of a level, as "(x, y) channel C = v", or empty.
std::string find_non_finite(const Image& level) {
  const auto pixels = level.pixels();
  for (size_t i = 0; i < pixels.size(); ++i)
    for (int c = 0; c < 4; ++c)
      if (!std::isfinite(pixels[i][c]))
        return fmt::format("{} at pixel ({}, {}) channel {}", pixels[i][c], i % static_cast<size_t>(level.width()),
                           i / static_cast<size_t>(level.width()), kChannels[c]);
  return {};
}

void validate_for_writing(const MipmapExr& texture) {
  if (texture.levels.empty()) throw internal_error("a MIP-mapped EXR needs at least level 0");
  const int width = texture.levels[0].width(), height = texture.levels[0].height();
  if (width < 1 || height < 1) throw internal_error("MIP level 0 has size {}x{}", width, height);
  const size_t expected = chain_length(width, height);
  if (texture.levels.size() != expected)
    throw internal_error("a {}x{} texture has {} MIP levels down to 1x1, not {}", width, height, expected,
                         texture.levels.size());
  for (size_t l = 0; l < texture.levels.size(); ++l) {
    const Image& level = texture.levels[l];
    if (level.width() != level_size(width, l) || level.height() != level_size(height, l))
      throw internal_error("MIP level {} of a {}x{} texture is {}x{}, expected {}x{}", l, width, height, level.width(),
                           level.height(), level_size(width, l), level_size(height, l));
    if (const std::string bad = find_non_finite(level); !bad.empty())
      throw internal_error("non-finite value {} in MIP level {}", bad, l);
  }
  for (const auto& [key, value] : texture.attributes)
    if (key.empty()) throw internal_error("MIP-mapped EXR attribute with an empty name");
}

// One level's RGB[A] as slices into the interleaved vec4 pixels of an Image.
Imf::FrameBuffer level_frame_buffer(glm::vec4* pixels, int width, int channels) {
  Imf::FrameBuffer frame_buffer;
  auto* base = reinterpret_cast<char*>(pixels);
  const size_t x_stride = sizeof(glm::vec4), y_stride = sizeof(glm::vec4) * static_cast<size_t>(width);
  for (int c = 0; c < channels; ++c)
    frame_buffer.insert(kChannels[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), x_stride, y_stride));
  return frame_buffer;
}

}  // namespace

void write_mipmap_exr(const fs::path& path, const MipmapExr& texture, bool write_alpha) {
  use_all_cores_for_exr();
  try {
    validate_for_writing(texture);
    const int channels = write_alpha ? 4 : 3;
    Imf::Header header(texture.levels[0].width(), texture.levels[0].height());
    header.setTileDescription(Imf::TileDescription(kTileSize, kTileSize, Imf::MIPMAP_LEVELS, Imf::ROUND_DOWN));
    header.compression() = Imf::ZIP_COMPRESSION;
    for (int c = 0; c < channels; ++c) header.channels().insert(kChannels[c], Imf::Channel(Imf::FLOAT));
    for (const auto& [key, value] : texture.attributes)
      header.insert(std::string(kAttributePrefix) + key, Imf::StringAttribute(value));
    AtomicOutput output(path);
    {
      Imf::TiledOutputFile out(output.temp_path().c_str(), header);
      for (int l = 0; l < out.numLevels(); ++l) {
        const Image& level = texture.levels[static_cast<size_t>(l)];
        // OpenEXR's Slice takes a mutable pointer even for output; it only reads through it.
        out.setFrameBuffer(level_frame_buffer(const_cast<glm::vec4*>(level.pixels().data()), level.width(), channels));
        out.writeTiles(0, out.numXTiles(l) - 1, 0, out.numYTiles(l) - 1, l);
      }
    }  // closed (offset table written) before it is moved into place
    output.commit();
  } catch (Error& e) {
    throw e.in_file(path.string());
  } catch (const std::exception& e) {
    throw internal_error("cannot write MIP-mapped EXR: {}", e.what()).in_file(path.string());
  }
}

MipmapExr read_mipmap_exr(const fs::path& path) {
  use_all_cores_for_exr();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw bad_input("cannot read MIP-mapped EXR: no such file").in_file(path.string());
  MipmapExr texture;
  try {
    Imf::MultiPartInputFile file(path.c_str());
    if (file.parts() != 1) throw bad_input("a MIP-mapped texture is one part, this EXR has {}", file.parts());
    const Imf::Header& header = file.header(0);
    if (header.hasType() && Imf::isDeepData(header.type())) throw bad_input("deep EXR data is not a texture");
    if (!header.hasTileDescription() || (header.hasType() && header.type() != Imf::TILEDIMAGE))
      throw bad_input("not a tiled EXR: a texture needs its MIP levels");
    const Imf::TileDescription tiles = header.tileDescription();
    if (tiles.mode != Imf::MIPMAP_LEVELS || tiles.roundingMode != Imf::ROUND_DOWN)
      throw bad_input("tiled EXR is not MIP-mapped with ROUND_DOWN levels");
    // Level 0 must be the whole image at the origin: the slices below address it from (0, 0).
    const Imath::Box2i data = header.dataWindow();
    if (data != header.displayWindow() || data.min.x != 0 || data.min.y != 0)
      throw bad_input("MIP-mapped EXR has an offset or partial data window");
    const int64_t width = int64_t{data.max.x} + 1, height = int64_t{data.max.y} + 1;
    if (width < 1 || height < 1 || width * height > kMaxLevelPixels)
      throw bad_input("MIP-mapped EXR has an invalid or oversized size {}x{}", width, height);
    for (const char* name : {"R", "G", "B"})
      if (!header.channels().findChannel(name)) throw bad_input("EXR has no channel '{}'", name);
    for (auto it = header.channels().begin(); it != header.channels().end(); ++it)
      if (it.channel().xSampling != 1 || it.channel().ySampling != 1)
        throw bad_input("subsampled EXR channel '{}' is not supported", it.name());
    const int channels = header.channels().findChannel("A") ? 4 : 3;
    for (auto it = header.begin(); it != header.end(); ++it) {
      const std::string_view name = it.name();
      if (!name.starts_with(kAttributePrefix)) continue;
      if (const auto* text = dynamic_cast<const Imf::StringAttribute*>(&it.attribute()))
        texture.attributes.emplace(name.substr(kAttributePrefix.size()), text->value());
    }

    Imf::TiledInputPart input(file, 0);
    for (int l = 0; l < input.numLevels(); ++l) {
      // Alpha starts at 1, so a file without it reads as opaque.
      Image& level = texture.levels.emplace_back(input.levelWidth(l), input.levelHeight(l), glm::vec4(0, 0, 0, 1));
      input.setFrameBuffer(level_frame_buffer(level.pixels().data(), level.width(), channels));
      input.readTiles(0, input.numXTiles(l) - 1, 0, input.numYTiles(l) - 1, l);
      if (const std::string bad = find_non_finite(level); !bad.empty())
        throw bad_input("non-finite value {} in MIP level {}", bad, l);
    }
  } catch (Error& e) {
    throw e.in_file(path.string());
  } catch (const std::bad_alloc&) {
    throw bad_input("EXR too large to read").in_file(path.string());
  } catch (const std::exception& e) {
    // Iex exceptions (truncated, corrupt, not an EXR at all) carry OpenEXR's own description.
    throw bad_input("cannot read MIP-mapped EXR: {}", e.what()).in_file(path.string());
  }
  return texture;
}

}  // namespace rayfold
