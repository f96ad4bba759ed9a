#include "engine/image/png.h"

#include <stb_image_write.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "engine/core/error.h"
#include "engine/core/file_io.h"
#include "engine/image/color.h"
#include "tests/support/test_paths.h"

namespace rayfold {
namespace fs = std::filesystem;
namespace {

// Values a little outside [0, 1] too, to exercise clamping.
Image random_image(int width, int height, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> value(-0.1f, 1.2f);
  Image image(width, height);
  for (glm::vec4& p : image.pixels()) p = glm::vec4(value(rng), value(rng), value(rng), value(rng));
  return image;
}

float clamp01(float v) { return std::clamp(v, 0.0f, 1.0f); }

void append(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<std::byte>*>(context);
  out->insert(out->end(), static_cast<std::byte*>(data), static_cast<std::byte*>(data) + size);
}

}  // namespace

TEST(Png, SrgbEncodingRoundTripsToHalfAStep) {
  test::ScratchDir dir;
  const Image image = random_image(37, 23, 1);
  write_png(dir / "srgb.png", image);
  const Image encoded = read_png(dir / "srgb.png", /*decode_srgb=*/false);
  ASSERT_EQ(encoded.width(), 37);
  ASSERT_EQ(encoded.height(), 23);
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      const glm::vec4 in = image.at(x, y);
      const glm::vec4 out = encoded.at(x, y);
      for (int c = 0; c < 3; ++c)
        ASSERT_NEAR(out[c], clamp01(linear_to_srgb(in[c])), 0.5 / 255 + 1e-6) << x << "," << y << " c" << c;
      ASSERT_NEAR(out.a, clamp01(in.a), 0.5 / 255 + 1e-6) << "alpha is stored linearly";
    }
  }
  // Decoding on read undoes the transfer function: back to linear within the step's size there.
  const Image linear = read_png(dir / "srgb.png", /*decode_srgb=*/true);
  for (size_t i = 0; i < linear.pixel_count(); ++i) {
    EXPECT_NEAR(linear.pixels()[i].g, srgb_to_linear(encoded.pixels()[i].g), 1e-6);
    EXPECT_EQ(linear.pixels()[i].a, encoded.pixels()[i].a);
  }
}

TEST(Png, LinearEncodingIsExactToQuantization) {
  test::ScratchDir dir;
  const Image image = random_image(16, 9, 2);
  write_png(dir / "linear.png", image, PngEncoding::Linear);
  const Image read = read_png(dir / "linear.png", false);
  for (size_t i = 0; i < image.pixel_count(); ++i) {
    for (int c = 0; c < 4; ++c) {
      const float expected = std::round(clamp01(image.pixels()[i][c]) * 255.0f) / 255.0f;
      ASSERT_EQ(read.pixels()[i][c], expected) << "pixel " << i << " c" << c;
    }
  }
}

TEST(Png, EveryLevelSurvives) {
  test::ScratchDir dir;
  Image ramp(256, 1);
  for (int x = 0; x < 256; ++x) ramp.at(x, 0) = glm::vec4(static_cast<float>(x) / 255.0f);
  write_png(dir / "ramp.png", ramp, PngEncoding::Linear);
  const Image read = read_png(dir / "ramp.png", false);
  for (int x = 0; x < 256; ++x) ASSERT_EQ(read.at(x, 0), ramp.at(x, 0)) << x;
}

TEST(Png, GreyAndJpegBytesDecode) {
  // A 2x2 grey PNG: grey replicates into RGB, alpha is 1.
  const uint8_t grey[4] = {0, 64, 128, 255};
  std::vector<std::byte> png;
  ASSERT_TRUE(stbi_write_png_to_func(append, &png, 2, 2, 1, grey, 2));
  const Image image = decode_image_bytes(png, false);
  ASSERT_EQ(image.width(), 2);
  EXPECT_EQ(image.at(1, 0), glm::vec4(64.0f / 255.0f, 64.0f / 255.0f, 64.0f / 255.0f, 1.0f));
  EXPECT_EQ(image.at(1, 1).b, 1.0f);

  // A flat JPEG: lossy, but a uniform block decodes within a couple of levels.
  std::vector<uint8_t> flat(8 * 8 * 3);
  for (size_t i = 0; i < flat.size(); i += 3) {
    flat[i] = 200;
    flat[i + 1] = 100;
    flat[i + 2] = 50;
  }
  std::vector<std::byte> jpeg;
  ASSERT_TRUE(stbi_write_jpg_to_func(append, &jpeg, 8, 8, 3, flat.data(), 95));
  const Image decoded = decode_image_bytes(jpeg, /*decode_srgb=*/true);
  EXPECT_NEAR(decoded.at(3, 3).r, srgb_to_linear(200.0f / 255.0f), 0.02);
  EXPECT_NEAR(decoded.at(3, 3).g, srgb_to_linear(100.0f / 255.0f), 0.02);
  EXPECT_NEAR(decoded.at(3, 3).b, srgb_to_linear(50.0f / 255.0f), 0.02);
  EXPECT_EQ(decoded.at(3, 3).a, 1.0f);
}

TEST(Png, BadFilesAreBadInput) {
  test::ScratchDir dir;
  write_text_file_atomic(dir / "garbage.png", "this is not an image at all");
  try {
    (void)read_png(dir / "garbage.png", false);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    EXPECT_EQ(*e.file(), (dir / "garbage.png").string());
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
  }
  try {
    (void)read_png(dir / "missing.png", false);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
  }
  // A valid PNG cut short.
  write_png(dir / "whole.png", random_image(64, 64, 3));
  std::vector<std::byte> bytes = read_file(dir / "whole.png");
  bytes.resize(bytes.size() / 2);
  EXPECT_THROW((void)decode_image_bytes(bytes, false), Error);
  EXPECT_THROW((void)decode_image_bytes({}, false), Error);
}

TEST(Png, FailedWriteLeavesNothing) {
  test::ScratchDir dir;
  fs::create_directories(dir / "taken.png");  // the destination cannot be replaced by a file
  EXPECT_THROW(write_png(dir / "taken.png", Image(4, 4, glm::vec4(0.5f))), Error);
  EXPECT_TRUE(fs::is_directory(dir / "taken.png"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1) << "a temporary was left";
  EXPECT_THROW(write_png(dir / "empty.png", Image()), Error);
  EXPECT_FALSE(fs::exists(dir / "empty.png"));
}

}  // namespace rayfold
