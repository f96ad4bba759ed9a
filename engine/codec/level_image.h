#pragma once
// A level image of a parameterized texture: what one 2D codec call codes (docs/design.md, "Texture compression").
// Values are signed — a Laplacian level holds the detail to add to the levels above it — and in
// the gamma-corrected domain the storage allocation measures error in.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace rayfold::codec {

struct LevelImage {
  uint32_t width = 0;
  uint32_t height = 0;
  std::vector<float> rgb;  // width·height·3, row-major, top row first, channels interleaved

  LevelImage() = default;
  LevelImage(uint32_t w, uint32_t h) : width(w), height(h), rgb(size_t{w} * h * 3, 0.0f) {}
  size_t texels() const { return size_t{width} * height; }
  float& at(uint32_t x, uint32_t y, int c) { return rgb[(size_t{y} * width + x) * 3 + c]; }
  float at(uint32_t x, uint32_t y, int c) const { return rgb[(size_t{y} * width + x) * 3 + c]; }
};

// Mean squared error per value (texels × 3 channels) between two images of one size.
double mean_squared_error(const LevelImage& a, const LevelImage& b);

// The two 2D codecs a level image can be coded with; the number is what streams store.
enum class LevelCodec : uint8_t {
  Dct = 1,      // block DCT, quantization, adaptive arithmetic coding (GPU-decodable layout)
  Wavelet = 2,  // JPEG 2000 through OpenJPEG
};
const char* to_string(LevelCodec codec);
LevelCodec parse_level_codec(const char* name);  // throws a usage error

}  // namespace rayfold::codec
