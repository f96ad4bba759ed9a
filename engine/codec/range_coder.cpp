// The adaptive binary range coder and its integer binarizations (range_coder.h).

#include "engine/codec/range_coder.h"

#include <bit>

namespace rayfold::codec {

void RangeEncoder::shift_low() {
  // A byte can be emitted once no later carry can reach it: the top byte of low is not 0xFF, or a
  // carry has just come out of it. Runs of 0xFF wait in cache_size_ until then.
  if (uint32_t(low_) < 0xFF000000u || (low_ >> 32) != 0) {
    const auto carry = uint8_t(low_ >> 32);
    uint8_t byte = cache_;
    do {
      if (!first_) out_.push_back(uint8_t(byte + carry));
      first_ = false;
      byte = 0xFF;
    } while (--cache_size_ != 0);
    cache_ = uint8_t(low_ >> 24);
  }
  ++cache_size_;
  low_ = (low_ & 0x00FFFFFFu) << 8;
}

void RangeEncoder::encode_direct(uint32_t value, int bits) {
  for (int i = bits - 1; i >= 0; --i) {
    range_ >>= 1;
    if ((value >> i) & 1u) low_ += range_;
    while (range_ < kTop) {
      range_ <<= 8;
      shift_low();
    }
  }
}

std::vector<uint8_t> RangeEncoder::finish() {
  // Any value in [low, low + range) decodes the same, so flush the one with the most trailing
  // zero bits: its last bytes are zeros the decoder supplies itself (a few bytes of a stream of
  // tens).
  for (int bits = 32; bits > 0; --bits) {
    const uint64_t mask = (uint64_t{1} << bits) - 1;
    const uint64_t v = (low_ + mask) & ~mask;
    if (v < low_ + range_) {
      low_ = v;
      break;
    }
  }
  for (int i = 0; i < 5; ++i) shift_low();
  // The decoder reads zeros past the end, so trailing zeros of the flush need not be stored; at
  // most four go, which keeps the decoder's overrun bound of a valid stream at four.
  for (int i = 0; i < 4 && !out_.empty() && out_.back() == 0; ++i) out_.pop_back();
  return std::move(out_);
}

RangeDecoder::RangeDecoder(std::span<const uint8_t> bytes) : bytes_(bytes) {
  for (int i = 0; i < 4; ++i) code_ = (code_ << 8) | next_byte();
}

uint32_t RangeDecoder::decode_direct(int bits) {
  uint32_t value = 0;
  for (int i = 0; i < bits; ++i) {
    range_ >>= 1;
    uint32_t bit = 0;
    if (code_ >= range_) {
      code_ -= range_;
      bit = 1;
    }
    value = (value << 1) | bit;
    while (range_ < kTop) {
      range_ <<= 8;
      code_ = (code_ << 8) | next_byte();
    }
  }
  return value;
}

namespace {

void encode_magnitude(RangeEncoder& rc, IntModel& model, uint32_t m) {
  const int k = std::bit_width(m) - 1;  // 0 … 30
  for (int j = 0; j < k; ++j) rc.encode(model.cls[j], 1);
  if (k < IntModel::kClasses - 1) rc.encode(model.cls[k], 0);
  if (k >= 1) {
    rc.encode(model.top[k], int((m >> (k - 1)) & 1u));
    if (k >= 2) rc.encode_direct(m & ((1u << (k - 1)) - 1u), k - 1);
  }
}

uint32_t decode_magnitude(RangeDecoder& rc, IntModel& model) {
  int k = 0;
  while (k < IntModel::kClasses - 1 && rc.decode(model.cls[k])) ++k;
  uint32_t m = 1;
  if (k >= 1) {
    m = (m << 1) | uint32_t(rc.decode(model.top[k]));
    if (k >= 2) m = (m << (k - 1)) | rc.decode_direct(k - 1);
  }
  return m;
}

}  // namespace

void encode_uint(RangeEncoder& rc, IntModel& model, uint32_t value) {
  if (value > IntModel::kMaxMagnitude) value = IntModel::kMaxMagnitude;
  rc.encode(model.zero, value != 0);
  if (value != 0) encode_magnitude(rc, model, value);
}

uint32_t decode_uint(RangeDecoder& rc, IntModel& model) {
  if (!rc.decode(model.zero)) return 0;
  return decode_magnitude(rc, model);
}

void encode_sint(RangeEncoder& rc, IntModel& model, int32_t value) {
  rc.encode(model.zero, value != 0);
  if (value == 0) return;
  rc.encode(model.sign, value < 0);
  const uint32_t m = value < 0 ? uint32_t(-(int64_t(value))) : uint32_t(value);
  encode_magnitude(rc, model, m > IntModel::kMaxMagnitude ? IntModel::kMaxMagnitude : m);
}

int32_t decode_sint(RangeDecoder& rc, IntModel& model) {
  if (!rc.decode(model.zero)) return 0;
  const bool negative = rc.decode(model.sign);
  const auto m = int32_t(decode_magnitude(rc, model));  // ≤ 2³¹ − 1
  return negative ? -m : m;
}

}  // namespace rayfold::codec
