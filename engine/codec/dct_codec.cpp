// The block-DCT level codec: transform, quantization, context modelling and the two decoder
// halves (dct_codec.h).

#include "engine/codec/dct_codec.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <numbers>

#include "engine/codec/level_codec.h"
#include "engine/codec/range_coder.h"
#include "engine/core/error.h"

namespace rayfold::codec {
namespace {

constexpr uint8_t kVersion = 1;
// Dead-zone quantization: AC magnitudes below kAcZeroThreshold steps become 0, others round with
// offset kAcRounding; DC residuals below kDcZeroThreshold steps become 0, others round.
constexpr float kAcZeroThreshold = 0.65f;
constexpr float kAcRounding = 0.5f;
constexpr double kDcZeroThreshold = 0.6;
constexpr float kCoWeight = 1.2247449f;  // √(3/2)

constexpr std::array<uint8_t, 64> kZigZag = {0,  1,  8,  16, 9,  2,  3,  10, 17, 24, 32, 25, 18, 11, 4,  5,
                                             12, 19, 26, 33, 40, 48, 41, 34, 27, 20, 13, 6,  7,  14, 21, 28,
                                             35, 42, 49, 56, 57, 50, 43, 36, 29, 22, 15, 23, 30, 37, 44, 51,
                                             58, 59, 52, 45, 38, 31, 39, 46, 53, 60, 61, 54, 47, 55, 62, 63};

// Frequency band of a zig-zag index: contexts share statistics within a band.
constexpr int kBands = 11;
constexpr std::array<uint8_t, 64> kBand = [] {
  std::array<uint8_t, 64> b{};
  for (int i = 0; i < 64; ++i)
    b[i] = uint8_t(i <= 3    ? std::max(i - 1, 0)
                   : i <= 5  ? 3
                   : i <= 9  ? 4
                   : i <= 14 ? 5
                   : i <= 20 ? 6
                   : i <= 27 ? 7
                   : i <= 35 ? 8
                   : i <= 44 ? 9
                             : 10);
  return b;
}();
constexpr int coarse_band(int band) { return band < 3 ? 0 : band < 6 ? 1 : band < 8 ? 2 : 3; }

// Bucket of the co-located magnitudes in the upper and left blocks.
inline int neighbour_bucket(uint32_t n) { return n == 0 ? 0 : n <= 2 ? 1 : n <= 6 ? 2 : 3; }

// M[k][n] = a(k)·cos((2n+1)kπ/16): forward C = M·X·Mᵀ, inverse X = Mᵀ·C·M.
struct DctMatrix {
  float m[8][8];
  DctMatrix() {
    for (int k = 0; k < 8; ++k)
      for (int n = 0; n < 8; ++n)
        m[k][n] = float((k == 0 ? std::sqrt(1.0 / 8.0) : 0.5) * std::cos((2 * n + 1) * k * std::numbers::pi / 16.0));
  }
};
const DctMatrix& dct_matrix() {
  static const DctMatrix matrix;
  return matrix;
}

void forward_dct(const float in[64], float out[64]) {
  const auto& m = dct_matrix().m;
  float t[64];
  for (int v = 0; v < 8; ++v)
    for (int i = 0; i < 8; ++i) {
      float s = 0.0f;
      for (int j = 0; j < 8; ++j) s += m[v][j] * in[j * 8 + i];
      t[v * 8 + i] = s;
    }
  for (int v = 0; v < 8; ++v)
    for (int u = 0; u < 8; ++u) {
      float s = 0.0f;
      for (int i = 0; i < 8; ++i) s += t[v * 8 + i] * m[u][i];
      out[v * 8 + u] = s;
    }
}

void inverse_dct(const float in[64], float out[64]) {
  const auto& m = dct_matrix().m;
  float t[64];
  for (int j = 0; j < 8; ++j)
    for (int u = 0; u < 8; ++u) {
      float s = 0.0f;
      for (int v = 0; v < 8; ++v) s += m[v][j] * in[v * 8 + u];
      t[j * 8 + u] = s;
    }
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i) {
      float s = 0.0f;
      for (int u = 0; u < 8; ++u) s += t[j * 8 + u] * m[u][i];
      out[j * 8 + i] = s;
    }
}

int32_t clamp_magnitude(int64_t v) { return int32_t(std::clamp<int64_t>(v, -kMaxDctMagnitude, kMaxDctMagnitude)); }

// MED (LOCO-I) prediction of a block's DC from its left, upper and upper-left blocks.
int64_t predict_dc(int64_t left, int64_t up, int64_t up_left) {
  if (up_left >= std::max(left, up)) return std::min(left, up);
  if (up_left <= std::min(left, up)) return std::max(left, up);
  return left + up - up_left;
}

// The context models; Bit and Int are adaptive models when coding and counters when estimating.
template <typename Bit, typename Int>
struct Contexts {
  Bit cbf[3][3];
  Bit sig[3][kBands][4][2];
  Bit last[3][kBands][4];
  Bit gt1[3][kBands][4];
  Bit gt2[3][4][4];
  Int rest[3][4];
  Int dc[3][12];
};

// What the DC and coded-block-flag contexts of a block and channel see of its neighbours.
struct Neighbours {
  const int32_t* up = nullptr;
  const int32_t* left = nullptr;
  const int32_t* up_left = nullptr;
  int cbf_context = 0;
  int64_t dc_prediction = 0;
  int dc_context = 0;
};

Neighbours neighbours(const DctCoefficients& k, const std::vector<uint8_t>& cbf, uint32_t bx, uint32_t by, int c) {
  Neighbours n;
  const size_t block = size_t{by} * k.blocks_x + bx;
  auto at = [&](size_t b) { return k.coefficients.data() + (b * 3 + c) * 64; };
  if (by > 0) {
    n.up = at(block - k.blocks_x);
    n.cbf_context += cbf[(block - k.blocks_x) * 3 + c];
  }
  if (bx > 0) {
    n.left = at(block - 1);
    n.cbf_context += cbf[(block - 1) * 3 + c];
  }
  if (bx > 0 && by > 0) n.up_left = at(block - k.blocks_x - 1);
  if (n.up && n.left) {
    const int64_t l = n.left[0], u = n.up[0], ul = n.up_left[0];
    n.dc_prediction = predict_dc(l, u, ul);
    const uint64_t activity = uint64_t(std::abs(l - ul) + std::abs(u - ul));
    n.dc_context = std::min(11, int(std::bit_width(activity)));
  } else if (n.left) {
    n.dc_prediction = n.left[0];
  } else if (n.up) {
    n.dc_prediction = n.up[0];
  }
  return n;
}

inline int neighbour_context(const Neighbours& n, int k) {
  uint32_t s = 0;
  if (n.up) s += uint32_t(std::min(std::abs(n.up[k]), 7));
  if (n.left) s += uint32_t(std::min(std::abs(n.left[k]), 7));
  return neighbour_bucket(s);
}

// Runs the coefficient syntax of the stream over all blocks, sending every binary decision to
// the sink: the range encoder, or the counters of estimate_dct_bytes.
template <typename Sink, typename Ctx>
void code_blocks(const DctCoefficients& k, Sink& sink, Ctx& ctx) {
  std::vector<uint8_t> cbf(k.block_count() * 3, 0);
  for (uint32_t by = 0; by < k.blocks_y; ++by)
    for (uint32_t bx = 0; bx < k.blocks_x; ++bx)
      for (int c = 0; c < 3; ++c) {
        const size_t block = size_t{by} * k.blocks_x + bx;
        const int32_t* q = k.coefficients.data() + (block * 3 + c) * 64;
        const Neighbours n = neighbours(k, cbf, bx, by, c);
        sink.sint(ctx.dc[c][n.dc_context], int32_t(int64_t(q[0]) - n.dc_prediction));
        int last = 0;
        for (int i = 63; i >= 1; --i)
          if (q[kZigZag[i]] != 0) {
            last = i;
            break;
          }
        cbf[block * 3 + c] = last > 0;
        sink.bit(ctx.cbf[c][n.cbf_context], last > 0);
        if (last == 0) continue;
        int previous = q[0] != 0;
        for (int i = 1; i <= last; ++i) {
          const int z = kZigZag[i];
          const int band = kBand[i];
          const int nb = neighbour_context(n, z);
          const int32_t v = q[z];
          if (i < 63) sink.bit(ctx.sig[c][band][nb][previous], v != 0);
          previous = v != 0;
          if (v == 0) continue;
          if (i < 63) sink.bit(ctx.last[c][band][nb], i == last);
          const uint32_t m = uint32_t(std::abs(v));
          sink.bit(ctx.gt1[c][band][nb], m > 1);
          if (m > 1) {
            const int cb = coarse_band(band);
            sink.bit(ctx.gt2[c][cb][nb], m > 2);
            if (m > 2) sink.uint(ctx.rest[c][cb], m - 3);
          }
          sink.sign(v < 0);
        }
      }
}

struct EncodeSink {
  RangeEncoder rc;
  void bit(BitModel& m, int b) { rc.encode(m, b); }
  void sign(int b) { rc.encode_direct(uint32_t(b), 1); }
  void sint(IntModel& m, int32_t v) { encode_sint(rc, m, v); }
  void uint(IntModel& m, uint32_t v) { encode_uint(rc, m, v); }
};

struct BitCount {
  uint32_t n[2] = {0, 0};
};
struct IntCount {
  BitCount zero, sign, cls[IntModel::kClasses], top[IntModel::kClasses];
};

// Counts the decisions of the same binarizations; equiprobable bits are summed directly.
struct CountSink {
  double direct_bits = 0.0;
  void bit(BitCount& m, int b) { ++m.n[b]; }
  void sign(int) { direct_bits += 1.0; }
  void magnitude(IntCount& m, uint32_t v) {
    const int k = std::bit_width(v) - 1;
    for (int j = 0; j < k; ++j) ++m.cls[j].n[1];
    if (k < IntModel::kClasses - 1) ++m.cls[k].n[0];
    if (k >= 1) {
      ++m.top[k].n[(v >> (k - 1)) & 1u];
      direct_bits += k - 1;
    }
  }
  void uint(IntCount& m, uint32_t v) {
    ++m.zero.n[v != 0];
    if (v != 0) magnitude(m, v);
  }
  void sint(IntCount& m, int32_t v) {
    ++m.zero.n[v != 0];
    if (v == 0) return;
    ++m.sign.n[v < 0];
    magnitude(m, uint32_t(std::abs(int64_t(v))));
  }
};

void check_finite(const LevelImage& image) {
  if (image.width == 0 || image.height == 0)
    throw bad_input("cannot code an empty {}x{} level image", image.width, image.height);
  if (image.width > kMaxLevelSide || image.height > kMaxLevelSide)
    throw bad_input("level image {}x{} exceeds the largest side {}", image.width, image.height, kMaxLevelSide);
  if (image.rgb.size() != image.texels() * 3)
    throw bad_input("level image {}x{} has {} values, expected {}", image.width, image.height, image.rgb.size(),
                    image.texels() * 3);
  for (float v : image.rgb)
    if (!std::isfinite(v)) throw bad_input("level image has a non-finite value");
}

}  // namespace

// Streams store the quality in quarter steps, one byte: at the rates content is coded at a level
// image is tens of bytes, and a float step would be a tenth of it.
uint8_t dct_quality_code(double quality) {
  return static_cast<uint8_t>(std::lround(std::clamp(quality, kMinQuality, kMaxQuality) * 4.0));
}
double dct_step_of_code(uint8_t code) { return std::exp2(4.0 - double(code) / 8.0); }
double dct_base_step(double quality) { return dct_step_of_code(dct_quality_code(quality)); }

std::array<float, 3 * 64> dct_step_table(float base_step) {
  std::array<float, 3 * 64> steps{};
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < 64; ++k) steps[c * 64 + k] = c == 1 ? base_step * kCoWeight : base_step;
  return steps;
}

DctCoefficients quantize_dct(const LevelImage& image, double quality) {
  check_finite(image);
  DctCoefficients k;
  k.width = image.width;
  k.height = image.height;
  k.blocks_x = (image.width + 7) / 8;
  k.blocks_y = (image.height + 7) / 8;
  k.steps = dct_step_table(float(dct_base_step(quality)));
  k.coefficients.assign(k.block_count() * 3 * 64, 0);
  float inverse[3];
  for (int c = 0; c < 3; ++c) inverse[c] = 1.0f / k.steps[c * 64];
  float channel[3][64], coefficient[64];
  for (uint32_t by = 0; by < k.blocks_y; ++by)
    for (uint32_t bx = 0; bx < k.blocks_x; ++bx) {
      // Pad by replicating the last column and row: smoother than zeros, so fewer bits.
      for (int j = 0; j < 8; ++j) {
        const uint32_t y = std::min(by * 8 + j, image.height - 1);
        for (int i = 0; i < 8; ++i) {
          const uint32_t x = std::min(bx * 8 + i, image.width - 1);
          const float* p = &image.rgb[(size_t{y} * image.width + x) * 3];
          const float r = p[0], g = p[1], b = p[2];
          channel[0][j * 8 + i] = 0.25f * r + 0.5f * g + 0.25f * b;   // Y
          channel[1][j * 8 + i] = 0.5f * r - 0.5f * b;                // Co
          channel[2][j * 8 + i] = -0.25f * r + 0.5f * g - 0.25f * b;  // Cg
        }
      }
      const size_t block = size_t{by} * k.blocks_x + bx;
      int32_t* out = k.coefficients.data() + block * 3 * 64;
      for (int c = 0; c < 3; ++c) {
        forward_dct(channel[c], coefficient);
        for (int z = 1; z < 64; ++z) {
          const float x = std::fabs(coefficient[z]) * inverse[c];
          const int32_t m =
              x < kAcZeroThreshold ? 0 : std::min(int32_t(std::min(x + kAcRounding, 1.0e9f)), kMaxDctMagnitude);
          out[c * 64 + z] = coefficient[z] < 0.0f ? -m : m;
        }
        // The DC is quantized as its residual from the decoder's prediction, with a dead zone: at
        // coarse steps a DC near a decision threshold then keeps its neighbours' value instead of
        // flickering between two levels, which costs bits and gains nothing.
        auto dc_at = [&](size_t b) { return int64_t(k.coefficients[(b * 3 + c) * 64]); };
        int64_t prediction = 0;
        if (bx > 0 && by > 0)
          prediction = predict_dc(dc_at(block - 1), dc_at(block - k.blocks_x), dc_at(block - k.blocks_x - 1));
        else if (bx > 0) prediction = dc_at(block - 1);
        else if (by > 0) prediction = dc_at(block - k.blocks_x);
        const double residual = std::clamp(double(coefficient[0]) * inverse[c] - double(prediction), -2.0e9, 2.0e9);
        const double r = std::fabs(residual) < kDcZeroThreshold ? 0.0 : std::round(residual);
        out[c * 64] = clamp_magnitude(prediction + int64_t(r));
      }
    }
  return k;
}

std::vector<uint8_t> encode_dct(const LevelImage& image, double quality) {
  const DctCoefficients k = quantize_dct(image, quality);
  std::vector<uint8_t> out;
  write_level_header(out, {.codec = LevelCodec::Dct, .version = kVersion, .width = k.width, .height = k.height});
  out.push_back(dct_quality_code(quality));
  EncodeSink sink;
  auto ctx = std::make_unique<Contexts<BitModel, IntModel>>();
  code_blocks(k, sink, *ctx);
  const std::vector<uint8_t> payload = sink.rc.finish();
  out.insert(out.end(), payload.begin(), payload.end());
  return out;
}

size_t estimate_dct_bytes(const LevelImage& image, double quality) {
  const DctCoefficients k = quantize_dct(image, quality);
  CountSink sink;
  using Counts = Contexts<BitCount, IntCount>;
  auto ctx = std::make_unique<Counts>();
  code_blocks(k, sink, *ctx);
  static_assert(sizeof(Counts) % sizeof(BitCount) == 0);
  const auto* counts = reinterpret_cast<const BitCount*>(ctx.get());
  double bits = sink.direct_bits;
  for (size_t i = 0; i < sizeof(Counts) / sizeof(BitCount); ++i) {
    const double n0 = counts[i].n[0], n1 = counts[i].n[1], n = n0 + n1;
    if (n == 0) continue;
    // Static entropy of the context with the probability clamped where the adaptive model's
    // saturates (31/2048), plus what it pays to learn: about 20 bits for a near-deterministic
    // context (Σ_k ½·(31/32)^k / ln 2), less for a short one.
    constexpr double kFloor = 31.0 / 2048.0;
    const double p0 = std::clamp(n0 / n, kFloor, 1.0 - kFloor);
    bits += -n0 * std::log2(p0) - n1 * std::log2(1.0 - p0);
    bits += std::min(20.0, 0.5 * n);
  }
  std::vector<uint8_t> header;
  write_level_header(header, {.codec = LevelCodec::Dct, .version = kVersion, .width = k.width, .height = k.height});
  return header.size() + 4 + size_t(std::ceil(bits / 8.0)) + 1;
}

DctCoefficients entropy_decode_dct(std::span<const uint8_t> stream) {
  LevelHeader header;
  size_t offset = read_level_header(stream, header);
  if (header.codec != LevelCodec::Dct) throw bad_input("not a DCT level stream (codec {})", int(header.codec));
  if (header.version != kVersion) throw bad_input("DCT level stream version {} is not supported", header.version);
  if (offset >= stream.size()) throw bad_input("DCT level stream is truncated before its quality");
  const uint8_t code = stream[offset++];
  if (code > dct_quality_code(kMaxQuality)) throw bad_input("DCT level stream has an invalid quality code {}", code);
  const float step = float(dct_step_of_code(code));
  const std::span<const uint8_t> payload = stream.subspan(offset);

  DctCoefficients k;
  k.width = header.width;
  k.height = header.height;
  k.blocks_x = (header.width + 7) / 8;
  k.blocks_y = (header.height + 7) / 8;
  k.steps = dct_step_table(step);
  // Every block costs at least 6 binary decisions (3 DC zero flags, 3 coded-block flags), each at
  // least −log₂(2017/2048) ≈ 0.022 bits, so a valid payload holds fewer than 61 blocks per byte:
  // this bounds what a forged header can make us allocate.
  if (k.block_count() > 64 * (payload.size() + 2))
    throw bad_input("DCT level stream of {} bytes is too short for {}x{} texels", stream.size(), k.width, k.height);
  k.coefficients.assign(k.block_count() * 3 * 64, 0);

  RangeDecoder rc(payload);
  auto ctx = std::make_unique<Contexts<BitModel, IntModel>>();
  std::vector<uint8_t> cbf(k.block_count() * 3, 0);
  for (uint32_t by = 0; by < k.blocks_y; ++by) {
    for (uint32_t bx = 0; bx < k.blocks_x; ++bx)
      for (int c = 0; c < 3; ++c) {
        const size_t block = size_t{by} * k.blocks_x + bx;
        int32_t* q = k.coefficients.data() + (block * 3 + c) * 64;
        const Neighbours n = neighbours(k, cbf, bx, by, c);
        q[0] = clamp_magnitude(n.dc_prediction + decode_sint(rc, ctx->dc[c][n.dc_context]));
        const int coded = rc.decode(ctx->cbf[c][n.cbf_context]);
        cbf[block * 3 + c] = uint8_t(coded);
        if (!coded) continue;
        int previous = q[0] != 0;
        for (int i = 1; i <= 63; ++i) {
          const int z = kZigZag[i];
          const int band = kBand[i];
          const int nb = neighbour_context(n, z);
          const int significant = i < 63 ? rc.decode(ctx->sig[c][band][nb][previous]) : 1;
          previous = significant;
          if (!significant) continue;
          const int is_last = i < 63 ? rc.decode(ctx->last[c][band][nb]) : 1;
          int64_t m = 1;
          if (rc.decode(ctx->gt1[c][band][nb])) {
            const int cb = coarse_band(band);
            m = 2;
            if (rc.decode(ctx->gt2[c][cb][nb])) m = 3 + int64_t(decode_uint(rc, ctx->rest[c][cb]));
          }
          const bool negative = rc.decode_direct(1) != 0;
          q[z] = clamp_magnitude(negative ? -m : m);
          if (is_last) break;
        }
      }
    if (rc.overran()) throw bad_input("DCT level stream is truncated");
  }
  if (rc.overran()) throw bad_input("DCT level stream is truncated");
  return k;
}

LevelImage dequantize_inverse_dct(const DctCoefficients& k) {
  if (k.width == 0 || k.height == 0 || k.blocks_x != (k.width + 7) / 8 || k.blocks_y != (k.height + 7) / 8 ||
      k.coefficients.size() != k.block_count() * 3 * 64)
    throw internal_error("inconsistent DCT coefficients of a {}x{} image", k.width, k.height);
  LevelImage image(k.width, k.height);
  float dequantized[64], channel[3][64];
  for (uint32_t by = 0; by < k.blocks_y; ++by)
    for (uint32_t bx = 0; bx < k.blocks_x; ++bx) {
      const int32_t* q = k.coefficients.data() + (size_t{by} * k.blocks_x + bx) * 3 * 64;
      for (int c = 0; c < 3; ++c) {
        const int32_t* qc = q + c * 64;
        const float* step = &k.steps[c * 64];
        bool ac = false;
        for (int z = 1; z < 64 && !ac; ++z) ac = qc[z] != 0;
        if (!ac) {
          // Detail levels are mostly flat blocks: their inverse DCT is the DC times a(0)².
          std::fill_n(channel[c], 64, float(qc[0]) * step[0] * 0.125f);
          continue;
        }
        for (int z = 0; z < 64; ++z) dequantized[z] = float(qc[z]) * step[z];
        inverse_dct(dequantized, channel[c]);
      }
      const uint32_t x0 = bx * 8, y0 = by * 8;
      const int nx = int(std::min(8u, k.width - x0)), ny = int(std::min(8u, k.height - y0));
      for (int j = 0; j < ny; ++j) {
        float* row = &image.rgb[(size_t{y0 + j} * k.width + x0) * 3];
        for (int i = 0; i < nx; ++i) {
          const float y = channel[0][j * 8 + i], co = channel[1][j * 8 + i], cg = channel[2][j * 8 + i];
          const float t = y - cg;
          row[i * 3 + 0] = t + co;
          row[i * 3 + 1] = y + cg;
          row[i * 3 + 2] = t - co;
        }
      }
    }
  return image;
}

}  // namespace rayfold::codec
