// The common front of the level codecs and their shared stream header (level_codec.h).

#include "engine/codec/level_codec.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "engine/codec/dct_codec.h"
#include "engine/codec/wavelet_codec.h"
#include "engine/core/error.h"

namespace rayfold::codec {

void write_varint(std::vector<uint8_t>& out, uint64_t value) {
  while (value >= 0x80) {
    out.push_back(uint8_t(value | 0x80));
    value >>= 7;
  }
  out.push_back(uint8_t(value));
}

uint64_t read_varint(std::span<const uint8_t> stream, size_t& offset) {
  uint64_t value = 0;
  for (int i = 0; i < 10; ++i) {
    if (offset >= stream.size()) throw bad_input("level stream is truncated in its header");
    const uint8_t byte = stream[offset++];
    value |= uint64_t(byte & 0x7F) << (7 * i);
    if ((byte & 0x80) == 0) return value;
  }
  throw bad_input("level stream has an overlong varint in its header");
}

void write_f32(std::vector<uint8_t>& out, float value) {
  const auto bits = std::bit_cast<uint32_t>(value);
  for (int i = 0; i < 4; ++i) out.push_back(uint8_t(bits >> (8 * i)));
}

float read_f32(std::span<const uint8_t> stream, size_t& offset) {
  if (stream.size() < 4 || offset > stream.size() - 4) throw bad_input("level stream is truncated in its header");
  uint32_t bits = 0;
  for (int i = 0; i < 4; ++i) bits |= uint32_t(stream[offset++]) << (8 * i);
  return std::bit_cast<float>(bits);
}

std::span<const uint8_t> level_stream_body(std::span<const uint8_t> stream) {
  LevelHeader header;
  return stream.subspan(read_level_header(stream, header));
}

std::vector<uint8_t> level_stream_of_body(std::span<const uint8_t> body, LevelCodec codec, uint32_t width,
                                          uint32_t height) {
  std::vector<uint8_t> stream;
  stream.reserve(body.size() + 8);
  write_level_header(stream, {.codec = codec, .version = 1, .width = width, .height = height});
  stream.insert(stream.end(), body.begin(), body.end());
  return stream;
}

LevelImage decode_level_body(std::span<const uint8_t> body, LevelCodec codec, uint32_t width, uint32_t height) {
  return decode_level(level_stream_of_body(body, codec, width, height));
}

void write_level_header(std::vector<uint8_t>& out, const LevelHeader& header) {
  out.push_back(uint8_t(header.codec));
  out.push_back(header.version);
  write_varint(out, header.width);
  write_varint(out, header.height);
}

LevelCodec level_stream_codec(std::span<const uint8_t> stream) {
  if (stream.empty()) throw bad_input("level stream is empty");
  switch (stream[0]) {
    case uint8_t(LevelCodec::Dct): return LevelCodec::Dct;
    case uint8_t(LevelCodec::Wavelet): return LevelCodec::Wavelet;
    default: throw bad_input("level stream has an unknown codec {}", stream[0]);
  }
}

size_t read_level_header(std::span<const uint8_t> stream, LevelHeader& header) {
  header.codec = level_stream_codec(stream);
  if (stream.size() < 2) throw bad_input("level stream is truncated in its header");
  header.version = stream[1];
  size_t offset = 2;
  const uint64_t width = read_varint(stream, offset);
  const uint64_t height = read_varint(stream, offset);
  if (width < 1 || height < 1 || width > kMaxLevelSide || height > kMaxLevelSide)
    throw bad_input("level stream has an invalid size {}x{} (sides 1 to {})", width, height, kMaxLevelSide);
  header.width = uint32_t(width);
  header.height = uint32_t(height);
  return offset;
}

std::vector<uint8_t> encode_level(const LevelImage& image, LevelCodec codec, double quality) {
  if (!std::isfinite(quality)) throw bad_input("level codec quality {} is not finite", quality);
  switch (codec) {
    case LevelCodec::Dct: return encode_dct(image, quality);
    case LevelCodec::Wavelet: return encode_wavelet(image, quality);
  }
  throw bad_input("unknown level codec {}", int(codec));
}

LevelImage decode_level(std::span<const uint8_t> stream) {
  switch (level_stream_codec(stream)) {
    case LevelCodec::Dct: return dequantize_inverse_dct(entropy_decode_dct(stream));
    case LevelCodec::Wavelet: return decode_wavelet(stream);
  }
  throw bad_input("level stream has an unknown codec");
}

std::vector<RatePoint> rate_distortion_curve(const LevelImage& image, LevelCodec codec,
                                             std::span<const double> qualities) {
  std::vector<RatePoint> curve;
  curve.reserve(qualities.size());
  for (double q : qualities) {
    const std::vector<uint8_t> stream = encode_level(image, codec, q);
    curve.push_back({.quality = q, .bytes = stream.size(), .mse = mean_squared_error(image, decode_level(stream))});
  }
  return curve;
}

std::vector<double> quality_ladder(LevelCodec codec) {
  std::vector<double> ladder;
  if (codec == LevelCodec::Wavelet) {
    // OpenJPEG's fixed-quality rate control includes nothing below a target of about 20 dB, so
    // the wavelet ladder starts at 11 and is denser at its low end instead.
    for (int q = 11; q < 16; ++q) ladder.push_back(q);
    for (int q = 16; q <= 30; q += 2) ladder.push_back(q);
    return ladder;
  }
  for (int q = 0; q <= 30; q += 2) ladder.push_back(q);
  return ladder;
}

}  // namespace rayfold::codec
