#pragma once
// The block-DCT level codec (docs/design.md, "Texture compression"): RGB → YCoCg, 8×8 orthonormal DCT-II, uniform
// dead-zone quantization, and context-adaptive binary range coding of the quantized coefficients.
// Its decoder is split in two so the player can run the second half in a compute shader:
// entropy_decode_dct (CPU, sequential) yields integer coefficients in the flat layout below, and
// dequantize_inverse_dct is the CPU reference of dequantization + inverse DCT + inverse colour
// transform.
//
// Quantization: the base step is s = 2^(4 − q/2), q the quality clamped to [0, 40] and rounded to
// a quarter. The step of
// a coefficient is s·w(c), w = 1 for Y and Cg and √(3/2) for Co, the same for all 64 frequencies:
// with the inverse transform below an error e in (Y, Co, Cg) costs 3e², 2e², 3e² of RGB squared
// error, so these weights equalize the rate–distortion slopes; the DCT being orthonormal, one step
// for all frequencies is the MSE-optimal choice. The encoder zeroes AC magnitudes below 0.65 steps
// (a dead zone) and rounds the others; it quantizes each DC as its residual from the decoder's
// prediction, zeroing residuals below 0.6 steps. The decoder reconstructs q·step.
//
// Stream (after the level header of level_codec.h):
//   u8    quality code 4·q (0 … 160); the base step is s = 2^(4 − code/8)
//   bytes range-coded coefficients to the end of the stream, block by block in raster order,
//         channels Y, Co, Cg per block: the DC as a residual from the MED prediction of the left,
//         upper and upper-left blocks' DCs; a coded-block flag; then AC coefficients in zig-zag
//         order with significance and last flags, magnitude and sign.
//
// GPU layout of DctCoefficients (mirror it in GLSL):
//   blocks_x = ⌈width/8⌉, blocks_y = ⌈height/8⌉
//   coefficients: int32, index ((by·blocks_x + bx)·3 + c)·64 + v·8 + u
//     block-major in raster order, then channel c (0 Y, 1 Co, 2 Cg), then natural (not zig-zag)
//     order: v the vertical frequency (row), u the horizontal one.
//   steps: float, index c·64 + v·8 + u.
//   Reconstruction of texel (x, y) = (8·bx + i, 8·by + j), kept only if x < width, y < height:
//     F(v,u)   = coefficients[…] · steps[c·64 + v·8 + u]
//     f(j,i)   = Σ_v Σ_u a(v)·a(u)·F(v,u)·cos((2j+1)vπ/16)·cos((2i+1)uπ/16),
//                a(0) = √(1/8), a(k>0) = 1/2
//     G = Y + Cg, t = Y − Cg, R = t + Co, B = t − Co
//   and the image is row-major RGB floats, top row first (level_image.h).

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/codec/level_image.h"

namespace rayfold::codec {

// The largest quantized magnitude; the encoder clamps to it (DC residuals then fit in int32).
inline constexpr int32_t kMaxDctMagnitude = (1 << 30) - 1;

struct DctCoefficients {
  uint32_t width = 0;
  uint32_t height = 0;
  uint32_t blocks_x = 0;
  uint32_t blocks_y = 0;
  std::array<float, 3 * 64> steps{};
  std::vector<int32_t> coefficients;  // blocks_x·blocks_y·3·64

  size_t block_count() const { return size_t{blocks_x} * blocks_y; }
};

double dct_base_step(double quality);
std::array<float, 3 * 64> dct_step_table(float base_step);

std::vector<uint8_t> encode_dct(const LevelImage& image, double quality);
// The forward transform and quantization of encode_dct, without entropy coding.
DctCoefficients quantize_dct(const LevelImage& image, double quality);
// First decoder half: the whole level stream (header included) → quantized coefficients.
// Throws bad_input for a malformed or truncated stream.
DctCoefficients entropy_decode_dct(std::span<const uint8_t> stream);
// Second decoder half (the CPU reference of the compute shader).
LevelImage dequantize_inverse_dct(const DctCoefficients& coefficients);

}  // namespace rayfold::codec
