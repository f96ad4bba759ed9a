// The level codecs (docs/design.md, "Texture compression"): round trips at the top of the quality ladder, odd and
// tiny sizes, rate–distortion monotonicity, the two-stage DCT decoder, determinism, robustness
// against truncated and corrupted streams, and the DCT size estimate.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "engine/codec/dct_codec.h"
#include "engine/codec/level_codec.h"
#include "engine/codec/range_coder.h"
#include "engine/core/error.h"
#include "engine/image/metrics.h"
#include "tests/support/synthetic_levels.h"

namespace rayfold::codec {
namespace {

using test::signed_residual;
using test::smooth_textured;

constexpr LevelCodec kCodecs[] = {LevelCodec::Dct, LevelCodec::Wavelet};

TEST(RangeCoder, RoundTripsBitsAndIntegers) {
  std::mt19937 rng(7);
  std::vector<int> bits;
  std::vector<int32_t> ints;
  RangeEncoder encoder;
  BitModel models[4];
  IntModel int_model, uint_model;
  for (int i = 0; i < 20000; ++i) {
    const int ctx = i % 4;
    const int bit = int(rng() % 100) < 10 + 25 * ctx;
    bits.push_back(bit);
    encoder.encode(models[ctx], bit);
    const int32_t v = int32_t(rng() % 2001) - 1000 + (i == 5 ? 0x7FFFFFFF - 1000 : 0);
    ints.push_back(v);
    encode_sint(encoder, int_model, v);
    encode_uint(encoder, uint_model, uint32_t(std::abs(v)));
    encoder.encode_direct(uint32_t(i) & 0x1FFu, 9);
  }
  const std::vector<uint8_t> bytes = encoder.finish();
  RangeDecoder decoder(bytes);
  BitModel dmodels[4];
  IntModel dint, duint;
  for (int i = 0; i < 20000; ++i) {
    ASSERT_EQ(decoder.decode(dmodels[i % 4]), bits[i]) << i;
    ASSERT_EQ(decode_sint(decoder, dint), ints[i]) << i;
    ASSERT_EQ(decode_uint(decoder, duint), uint32_t(std::abs(ints[i]))) << i;
    ASSERT_EQ(decoder.decode_direct(9), uint32_t(i) & 0x1FFu) << i;
  }
  EXPECT_FALSE(decoder.overran());
}

TEST(LevelCodec, HighestQualityRoundTripsAbove50dB) {
  for (LevelCodec codec : kCodecs) {
    const double top = quality_ladder(codec).back();
    for (const LevelImage& image : {smooth_textured(128, 96), signed_residual(96, 128)}) {
      const std::vector<uint8_t> stream = encode_level(image, codec, top);
      const LevelImage decoded = decode_level(stream);
      ASSERT_EQ(decoded.width, image.width);
      ASSERT_EQ(decoded.height, image.height);
      EXPECT_GE(psnr_db(mean_squared_error(image, decoded)), 50.0) << to_string(codec);
    }
  }
}

TEST(LevelCodec, AnySizeWorks) {
  const uint32_t sizes[][2] = {{1, 1}, {2, 2}, {3, 5}, {17, 9}, {1, 37}, {64, 64}, {65, 3}};
  for (LevelCodec codec : kCodecs)
    for (const auto& s : sizes)
      for (const LevelImage& image : {smooth_textured(s[0], s[1]), signed_residual(s[0], s[1])}) {
        SCOPED_TRACE(fmt::format("{} {}x{}", to_string(codec), s[0], s[1]));
        const LevelImage decoded = decode_level(encode_level(image, codec, 24.0));
        ASSERT_EQ(decoded.width, s[0]);
        ASSERT_EQ(decoded.height, s[1]);
        EXPECT_GE(psnr_db(mean_squared_error(image, decoded)), 45.0);
        const LevelImage coarse = decode_level(encode_level(image, codec, 0.0));
        ASSERT_EQ(coarse.width, s[0]);
        ASSERT_EQ(coarse.height, s[1]);
      }
}

// Bytes may fall by at most 10% + 8 bytes from one rung to the next (at a few dozen bytes, a coarse
// step that straddles the DC values can cost more than the next finer one) and grow over the ladder by ≥ 100×; MSE may
// rise by at most 10% from one rung to the next and falls over the ladder by ≥ 1000×.
TEST(LevelCodec, RateDistortionIsMonotoneOverTheLadder) {
  for (LevelCodec codec : kCodecs)
    for (const LevelImage& image : {smooth_textured(128, 128), signed_residual(128, 128)}) {
      const std::vector<double> ladder = quality_ladder(codec);
      ASSERT_GE(ladder.size(), 12u);
      const std::vector<RatePoint> curve = rate_distortion_curve(image, codec, ladder);
      for (size_t i = 1; i < curve.size(); ++i) {
        SCOPED_TRACE(fmt::format("{} quality {}", to_string(codec), curve[i].quality));
        EXPECT_GT(curve[i].quality, curve[i - 1].quality);
        EXPECT_GE(double(curve[i].bytes), 0.9 * double(curve[i - 1].bytes) - 8.0);
        EXPECT_LE(curve[i].mse, 1.1 * curve[i - 1].mse + 1e-12);
      }
      EXPECT_LT(curve.back().mse * 1000.0, curve.front().mse) << to_string(codec);
      EXPECT_GT(curve.back().bytes, 100 * curve.front().bytes) << to_string(codec);
      EXPECT_LT(curve.front().bytes, 300u) << to_string(codec) << ": the coarsest rung is a few bytes";
    }
}

// The second decoder half written out naively in double precision from dct_codec.h's layout:
// F(v,u) = q·step, f(j,i) = Σ_v Σ_u a(v)·a(u)·F(v,u)·cos((2j+1)vπ/16)·cos((2i+1)uπ/16), then
// YCoCg → RGB.
std::vector<double> reference_inverse_dct(const DctCoefficients& k) {
  const double pi = 3.14159265358979323846;
  auto a = [](int f) { return f == 0 ? std::sqrt(1.0 / 8) : 0.5; };
  std::vector<double> rgb(size_t{k.width} * k.height * 3);
  for (uint32_t by = 0; by < k.blocks_y; ++by)
    for (uint32_t bx = 0; bx < k.blocks_x; ++bx)
      for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) {
          const uint32_t x = bx * 8 + uint32_t(i), y = by * 8 + uint32_t(j);
          if (x >= k.width || y >= k.height) continue;
          double ycocg[3] = {0, 0, 0};
          for (int c = 0; c < 3; ++c)
            for (int v = 0; v < 8; ++v)
              for (int u = 0; u < 8; ++u) {
                const size_t index = ((size_t{by} * k.blocks_x + bx) * 3 + size_t(c)) * 64 + size_t(v * 8 + u);
                const double F = double(k.coefficients[index]) * double(k.steps[size_t(c * 64 + v * 8 + u)]);
                ycocg[c] += a(v) * a(u) * F * std::cos((2 * j + 1) * v * pi / 16) * std::cos((2 * i + 1) * u * pi / 16);
              }
          const double g = ycocg[0] + ycocg[2], t = ycocg[0] - ycocg[2];
          double* out = &rgb[(size_t{y} * k.width + x) * 3];
          out[0] = t + ycocg[1];
          out[1] = g;
          out[2] = t - ycocg[1];
        }
  return rgb;
}

TEST(DctCodec, TwoStageDecodeEqualsDecodeLevel) {
  const LevelImage image = smooth_textured(77, 45);
  for (double q : {4.0, 16.0, 30.0}) {
    SCOPED_TRACE(fmt::format("quality {}", q));
    const std::vector<uint8_t> stream = encode_level(image, LevelCodec::Dct, q);
    const DctCoefficients k = entropy_decode_dct(stream);
    EXPECT_EQ(k.blocks_x, 10u);
    EXPECT_EQ(k.blocks_y, 6u);
    EXPECT_EQ(k.coefficients.size(), 10u * 6u * 3u * 64u);
    EXPECT_EQ(k.coefficients, quantize_dct(image, q).coefficients) << "entropy coding is lossless";
    EXPECT_FLOAT_EQ(k.steps[0], float(dct_base_step(q)));
    // The second half, and the whole decoder, against the naive double-precision inverse DCT.
    const LevelImage two_stage = dequantize_inverse_dct(k), whole = decode_level(stream);
    const std::vector<double> reference = reference_inverse_dct(k);
    ASSERT_EQ(two_stage.rgb.size(), reference.size());
    ASSERT_EQ(whole.rgb.size(), reference.size());
    double worst = 0, largest = 0;
    for (size_t n = 0; n < reference.size(); ++n) {
      worst = std::max(
          {worst, std::abs(double(two_stage.rgb[n]) - reference[n]), std::abs(double(whole.rgb[n]) - reference[n])});
      largest = std::max(largest, std::abs(reference[n]));
    }
    std::printf("quality %.0f: worst deviation from the double inverse DCT %.3g (values up to %.3g)\n", q, worst,
                largest);
    // A float inverse DCT: measured 1.1e-16 (quality 4, DC-only blocks), 1.9e-7 (16) and 2.8e-7
    // (30) on values up to 0.87; 2e-6 leaves float rounding room, while a wrong basis, scale or
    // layout is off by the size of the coefficients.
    EXPECT_GT(largest, 0.1) << "a test image with content";
    EXPECT_LT(worst, 2e-6);
  }
}

TEST(LevelCodec, EncodingIsDeterministic) {
  const LevelImage image = signed_residual(100, 60);
  for (LevelCodec codec : kCodecs)
    for (double q : {6.0, 20.0})
      EXPECT_EQ(encode_level(image, codec, q), encode_level(image, codec, q)) << to_string(codec);
}

// Decoding a damaged stream yields an image of the header's size or throws rayfold::Error.
void decode_or_throw(std::span<const uint8_t> stream) {
  try {
    const LevelImage image = decode_level(stream);
    EXPECT_EQ(image.rgb.size(), image.texels() * 3);
    EXPECT_GE(image.width, 1u);
    EXPECT_GE(image.height, 1u);
    // Damage may change values but never makes one non-finite, which would poison a texture sum.
    size_t non_finite = 0;
    for (const float v : image.rgb) non_finite += !std::isfinite(v);
    EXPECT_EQ(non_finite, 0u) << "of " << image.rgb.size() << " decoded values";
  } catch (const Error&) {
  }
}

TEST(LevelCodec, TruncatedAndCorruptedStreamsNeverCrash) {
  const LevelImage image = smooth_textured(24, 20);
  for (LevelCodec codec : kCodecs) {
    const std::vector<uint8_t> stream = encode_level(image, codec, 14.0);
    for (size_t n = 0; n < stream.size(); ++n) {
      SCOPED_TRACE(fmt::format("{} truncated to {} of {}", to_string(codec), n, stream.size()));
      const std::vector<uint8_t> cut(stream.begin(), stream.begin() + ptrdiff_t(n));
      if (codec == LevelCodec::Dct && n < stream.size() - 4) {
        EXPECT_THROW(decode_level(cut), Error);  // its range coder detects truncation
      } else {
        decode_or_throw(cut);
      }
    }
    std::mt19937 rng(1234);
    for (int trial = 0; trial < 300; ++trial) {
      std::vector<uint8_t> damaged = stream;
      const int flips = 1 + int(rng() % 4);
      for (int f = 0; f < flips; ++f) damaged[rng() % damaged.size()] ^= uint8_t(1u << (rng() % 8));
      SCOPED_TRACE(fmt::format("{} trial {}", to_string(codec), trial));
      decode_or_throw(damaged);
    }
  }
  std::mt19937 rng(99);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<uint8_t> garbage(1 + rng() % 64);
    for (uint8_t& b : garbage) b = uint8_t(rng());
    garbage[0] = uint8_t(1 + trial % 2);
    decode_or_throw(garbage);
  }
}

TEST(LevelCodec, RejectsBadHeadersAndInputs) {
  EXPECT_THROW(decode_level({}), Error);
  const uint8_t unknown[] = {7, 1, 4, 4};
  EXPECT_THROW(decode_level(unknown), Error);
  const uint8_t zero_size[] = {1, 1, 0, 4, 0, 0, 0x80, 0x3f};
  EXPECT_THROW(decode_level(zero_size), Error);
  const uint8_t huge[] = {1, 1, 0xFF, 0xFF, 0x7F, 4, 0, 0, 0x80, 0x3f};
  EXPECT_THROW(decode_level(huge), Error);
  // A 16384×16384 header on a few bytes: rejected before allocating.
  const uint8_t big[] = {1, 1, 0x80, 0x80, 0x01, 0x80, 0x80, 0x01, 0, 0, 0x80, 0x3f, 1, 2, 3};
  EXPECT_THROW(decode_level(big), Error);
  LevelImage nan(2, 2);
  nan.rgb[3] = NAN;
  for (LevelCodec codec : kCodecs) {
    EXPECT_THROW(encode_level(nan, codec, 10.0), Error);
    EXPECT_THROW(encode_level(LevelImage(), codec, 10.0), Error);
  }
}

// The estimate stays within 0.5–2× of the real size wherever the stream is over 64 bytes, and
// within 32 bytes below that; like the real size it falls by at most 10% + 8 bytes from one rung
// to the next.
TEST(DctCodec, SizeEstimateTracksTheRealSize) {
  for (const LevelImage& image :
       {smooth_textured(64, 64), signed_residual(64, 64), smooth_textured(256, 256), signed_residual(256, 256)}) {
    size_t previous = 0;
    for (double q : quality_ladder(LevelCodec::Dct)) {
      const size_t real = encode_level(image, LevelCodec::Dct, q).size();
      const size_t estimate = estimate_dct_bytes(image, q);
      SCOPED_TRACE(fmt::format("{}x{} quality {}: real {} estimate {}", image.width, image.height, q, real, estimate));
      if (real > 64) {
        EXPECT_GE(double(estimate), 0.5 * double(real));
        EXPECT_LE(double(estimate), 2.0 * double(real));
      } else {
        EXPECT_LE(std::abs(double(estimate) - double(real)), 32.0);
      }
      EXPECT_GE(double(estimate), 0.9 * double(previous) - 8.0);
      previous = estimate;
    }
  }
}

}  // namespace
}  // namespace rayfold::codec
