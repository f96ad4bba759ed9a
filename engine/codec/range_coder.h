#pragma once
// An adaptive binary range coder — a carry-propagating encoder over a 32-bit range with 11-bit
// adaptive bit probabilities, in the manner of LZMA's — and adaptive binarizations of integers on
// top of it. It is the entropy coder of the DCT level codec (docs/design.md, "Texture compression").

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace rayfold::codec {

// The adaptive probability that the next bit is 0, in units of 1/2048. Each coded bit moves it
// 1/32 of the way towards what was seen, so it follows local statistics within a few dozen bits.
struct BitModel {
  static constexpr int kBits = 11;
  static constexpr uint32_t kOne = 1u << kBits;
  static constexpr int kShift = 5;
  uint16_t p = kOne / 2;
};

class RangeEncoder {
 public:
  RangeEncoder() { out_.reserve(256); }

  void encode(BitModel& model, int bit) {
    const uint32_t bound = (range_ >> BitModel::kBits) * model.p;
    if (bit == 0) {
      range_ = bound;
      model.p = uint16_t(model.p + ((BitModel::kOne - model.p) >> BitModel::kShift));
    } else {
      low_ += bound;
      range_ -= bound;
      model.p = uint16_t(model.p - (model.p >> BitModel::kShift));
    }
    while (range_ < kTop) {
      range_ <<= 8;
      shift_low();
    }
  }
  // `bits` (≤ 32) equiprobable bits of value, most significant first.
  void encode_direct(uint32_t value, int bits);
  // Flushes and returns the stream. The encoder is spent afterwards.
  std::vector<uint8_t> finish();

 private:
  static constexpr uint32_t kTop = 1u << 24;
  void shift_low();

  uint64_t low_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;
  uint64_t cache_size_ = 1;
  bool first_ = true;  // the first byte out is always 0 and is not stored
  std::vector<uint8_t> out_;
};

// Decodes what RangeEncoder wrote. Past the end of its bytes it reads zeros and counts them: a
// stream that was not truncated needs at most kMaxOverrun of them, so overrun() > kMaxOverrun
// means truncated or garbage input. It never reads outside the span.
class RangeDecoder {
 public:
  static constexpr size_t kMaxOverrun = 4;
  explicit RangeDecoder(std::span<const uint8_t> bytes);

  int decode(BitModel& model) {
    const uint32_t bound = (range_ >> BitModel::kBits) * model.p;
    int bit;
    if (code_ < bound) {
      range_ = bound;
      model.p = uint16_t(model.p + ((BitModel::kOne - model.p) >> BitModel::kShift));
      bit = 0;
    } else {
      code_ -= bound;
      range_ -= bound;
      model.p = uint16_t(model.p - (model.p >> BitModel::kShift));
      bit = 1;
    }
    while (range_ < kTop) {
      range_ <<= 8;
      code_ = (code_ << 8) | next_byte();
    }
    return bit;
  }
  uint32_t decode_direct(int bits);
  size_t overrun() const { return overrun_; }
  bool overran() const { return overrun_ > kMaxOverrun; }

 private:
  static constexpr uint32_t kTop = 1u << 24;
  uint32_t next_byte() {
    if (pos_ < bytes_.size()) return bytes_[pos_++];
    ++overrun_;
    return 0;
  }

  std::span<const uint8_t> bytes_;
  size_t pos_ = 0;
  size_t overrun_ = 0;
  uint32_t code_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
};

// Adaptive binarization of an integer: a zero flag, for signed values a sign, then the magnitude
// m ≥ 1 as its exp-Golomb class k = ⌊log₂ m⌋ in unary (one adaptive bit per class) and the k bits
// below the leading one, the first of them adaptive per class and the rest equiprobable.
// Magnitudes are at most kMaxMagnitude; decoding never yields more.
struct IntModel {
  static constexpr int kClasses = 31;
  static constexpr uint32_t kMaxMagnitude = 0x7FFFFFFFu;
  BitModel zero;
  BitModel sign;
  BitModel cls[kClasses];
  BitModel top[kClasses];
};

void encode_uint(RangeEncoder& rc, IntModel& model, uint32_t value);  // value ≤ kMaxMagnitude
uint32_t decode_uint(RangeDecoder& rc, IntModel& model);
void encode_sint(RangeEncoder& rc, IntModel& model, int32_t value);  // |value| ≤ kMaxMagnitude
int32_t decode_sint(RangeDecoder& rc, IntModel& model);

}  // namespace rayfold::codec
