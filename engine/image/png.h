#pragma once
// 8-bit PNG output (previews, figures) and PNG/JPEG input (glTF textures, test references),
// through stb. Pixels are always RGBA; alpha is stored and read linearly.

#include <cstddef>
#include <filesystem>
#include <span>

#include "engine/image/image.h"

namespace rayfold {

enum class PngEncoding {
  Srgb,    // linear values pass through linear_to_srgb() before quantization: for viewing
  Linear,  // values are quantized as they are: for data (masks, normals, already-encoded colour)
};

// Values are clamped to [0, 1] and rounded to the nearest of 256 levels. Atomic: the file is
// complete or absent.
void write_png(const std::filesystem::path& path, const Image& image, PngEncoding encoding = PngEncoding::Srgb);

// Decodes any image stb reads (PNG, JPEG, ...; 8- or 16-bit; grey, grey+alpha, RGB, RGBA) to
// RGBA in [0, 1], missing alpha as 1. With decode_srgb the colour channels pass through
// srgb_to_linear(), as glTF base colour and emissive textures require.
Image read_png(const std::filesystem::path& path, bool decode_srgb);
Image decode_image_bytes(std::span<const std::byte> bytes, bool decode_srgb);

}  // namespace rayfold
