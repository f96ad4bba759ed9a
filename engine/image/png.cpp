#include "engine/image/png.h"

#include <stb_image.h>
#include <stb_image_write.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/image/color.h"

namespace rayfold {
namespace {

uint8_t quantize_unorm8(float v) {
  // The negated comparison also sends NaN to 0 rather than into undefined float→int conversion.
  if (!(v > 0.0f)) return 0;
  if (v >= 1.0f) return 255;
  return static_cast<uint8_t>(std::lround(v * 255.0f));
}

void append_bytes(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<std::byte>*>(context);
  const auto* first = static_cast<const std::byte*>(data);
  out->insert(out->end(), first, first + size);
}

struct StbiFree {
  void operator()(void* p) const { stbi_image_free(p); }
};

}  // namespace

void write_png(const std::filesystem::path& path, const Image& image, PngEncoding encoding) {
  if (image.empty()) throw internal_error("cannot write an empty image as PNG").in_file(path.string());
  if (image.width() > INT_MAX / 4) throw internal_error("image too wide for PNG").in_file(path.string());
  std::vector<uint8_t> rgba8(image.pixel_count() * 4);
  const auto pixels = image.pixels();
  for (size_t i = 0; i < pixels.size(); ++i) {
    glm::vec4 p = pixels[i];
    if (encoding == PngEncoding::Srgb) {
      p.r = linear_to_srgb(p.r);
      p.g = linear_to_srgb(p.g);
      p.b = linear_to_srgb(p.b);
    }
    for (int c = 0; c < 4; ++c) rgba8[4 * i + static_cast<size_t>(c)] = quantize_unorm8(p[c]);
  }
  std::vector<std::byte> encoded;
  if (!stbi_write_png_to_func(append_bytes, &encoded, image.width(), image.height(), 4, rgba8.data(),
                              image.width() * 4))
    throw internal_error("PNG encoding failed").in_file(path.string());
  write_file_atomic(path, encoded);
}

Image decode_image_bytes(std::span<const std::byte> bytes, bool decode_srgb) {
  if (bytes.empty()) throw bad_input("cannot decode image: no data");
  if (bytes.size() > static_cast<size_t>(INT_MAX)) throw bad_input("image data too large to decode");
  const auto* data = reinterpret_cast<const stbi_uc*>(bytes.data());
  const int size = static_cast<int>(bytes.size());
  int width = 0, height = 0, channels_in_file = 0;
  Image image;
  // 16-bit sources keep their precision; everything else decodes at 8 bits.
  if (stbi_is_16_bit_from_memory(data, size)) {
    std::unique_ptr<stbi_us, StbiFree> decoded(
        stbi_load_16_from_memory(data, size, &width, &height, &channels_in_file, 4));
    if (!decoded) throw bad_input("cannot decode image: {}", stbi_failure_reason());
    image = Image(width, height);
    const auto floats = image.floats();
    for (size_t i = 0; i < floats.size(); ++i) floats[i] = static_cast<float>(decoded.get()[i]) / 65535.0f;
  } else {
    std::unique_ptr<stbi_uc, StbiFree> decoded(
        stbi_load_from_memory(data, size, &width, &height, &channels_in_file, 4));
    if (!decoded) throw bad_input("cannot decode image: {}", stbi_failure_reason());
    image = Image(width, height);
    const auto floats = image.floats();
    for (size_t i = 0; i < floats.size(); ++i) floats[i] = static_cast<float>(decoded.get()[i]) / 255.0f;
  }
  return decode_srgb ? srgb_to_linear(std::move(image)) : image;
}

Image read_png(const std::filesystem::path& path, bool decode_srgb) {
  const std::vector<std::byte> bytes = read_file(path);
  try {
    return decode_image_bytes(bytes, decode_srgb);
  } catch (Error& e) {
    throw e.in_file(path.string());
  }
}

}  // namespace rayfold
