#pragma once
// The common front of the two 2D level codecs (docs/design.md, "Texture compression"): encode a level image with a
// chosen codec at a quality, decode any level stream, and measure rate–distortion curves for the
// storage allocation.
//
// Every level stream starts with the same self-describing header:
//   byte 0      codec (LevelCodec: 1 = DCT, 2 = wavelet)
//   byte 1      format version of that codec's stream (currently 1)
//   varint      width  (LEB128, 1 … kMaxLevelSide)
//   varint      height (LEB128, 1 … kMaxLevelSide)
// followed by the codec's own fields (dct_codec.h, wavelet_codec.h).
//
// Quality is one scale for both codecs: each +2 roughly halves the error amplitude (+6 dB PSNR).
// The DCT codec's quantization step is 2^(4 − quality/2) (dct_codec.h); the wavelet codec aims
// at the PSNR the DCT codec reaches at high rate with that step, 3.01·quality − 13.3 dB
// (peak 1, wavelet_codec.h). Qualities are clamped to [0, 40].

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/codec/level_image.h"

namespace rayfold::codec {

inline constexpr uint32_t kMaxLevelSide = 16384;
inline constexpr double kMinQuality = 0.0;
inline constexpr double kMaxQuality = 40.0;

// Throws bad_input for an empty image or one with non-finite values.
std::vector<uint8_t> encode_level(const LevelImage& image, LevelCodec codec, double quality);
// Throws bad_input for any malformed, truncated or unknown stream; never reads outside it.
LevelImage decode_level(std::span<const uint8_t> stream);
// The codec a stream was written with (its first byte); throws bad_input if none.
LevelCodec level_stream_codec(std::span<const uint8_t> stream);

struct RatePoint {
  double quality = 0.0;
  size_t bytes = 0;
  double mse = 0.0;  // per value, against the input
};
std::vector<RatePoint> rate_distortion_curve(const LevelImage& image, LevelCodec codec,
                                             std::span<const double> qualities);
// DCT: 16 qualities 0, 2, …, 30, from a few dozen bytes (DC only or nothing) to ≈ 72 dB.
// Wavelet: 13 qualities 11 … 15, 16, 18, …, 30, from the bare J2K headers (≈ 200 bytes) to ≈ 77 dB.
std::vector<double> quality_ladder(LevelCodec codec);

// A fast estimate of encode_level(image, Dct, quality).size(): the same transform and
// quantization, then per-context empirical entropies of the coded symbols instead of arithmetic
// coding. Monotone in quality in practice; within a factor 0.5–2 of the real size (tested).
size_t estimate_dct_bytes(const LevelImage& image, double quality);

// Inside an .rfpack a level stream is stored without its header — the content info names each
// image's codec and size — since at the rates content is coded at the header would be a tenth
// of a typical stream. `level_stream_body` is the stream after its header; `decode_level_body`
// decodes such a body as the current version of `codec` for a width × height image.
std::span<const uint8_t> level_stream_body(std::span<const uint8_t> stream);
LevelImage decode_level_body(std::span<const uint8_t> body, LevelCodec codec, uint32_t width, uint32_t height);
// The whole stream of such a body: its header put back, for decoders that take streams.
std::vector<uint8_t> level_stream_of_body(std::span<const uint8_t> body, LevelCodec codec, uint32_t width,
                                          uint32_t height);

// --- The shared stream header (used by the codecs) ---
struct LevelHeader {
  LevelCodec codec = LevelCodec::Dct;
  uint8_t version = 1;
  uint32_t width = 0;
  uint32_t height = 0;
};
void write_level_header(std::vector<uint8_t>& out, const LevelHeader& header);
// Parses and validates the header; returns the offset of the codec's own fields.
size_t read_level_header(std::span<const uint8_t> stream, LevelHeader& header);
void write_varint(std::vector<uint8_t>& out, uint64_t value);
// Reads a LEB128 varint of at most 10 bytes at offset (advanced); throws bad_input if truncated.
uint64_t read_varint(std::span<const uint8_t> stream, size_t& offset);
void write_f32(std::vector<uint8_t>& out, float value);  // little-endian IEEE 754
float read_f32(std::span<const uint8_t> stream, size_t& offset);

}  // namespace rayfold::codec
