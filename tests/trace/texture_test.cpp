// TextureSet: sRGB decoding, bilinear filtering with repeat wrapping, and the mip pyramid the
// ray cone reads after a bounce.

#include <gtest/gtest.h>

#include "engine/image/color.h"
#include "engine/trace/texture.h"

namespace rayfold {
namespace {

Scene scene_with_texture(Image image, bool srgb = true) {
  Scene scene;
  Texture t;
  t.name = "t";
  t.image = std::move(image);
  t.srgb = srgb;
  scene.textures.push_back(std::move(t));
  return scene;
}

// A 4×2 checker of 8-bit values 0 and 1 (k/255, as the glTF loader delivers them).
Image checker() {
  Image image(4, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x) image.at(x, y) = glm::vec4(glm::vec3((x + y) % 2 ? 1.0f : 0.0f), 1.0f);
  return image;
}

TEST(Texture, TexelCentresDecodeSrgbExactly) {
  Image image(2, 1);
  image.at(0, 0) = glm::vec4(128.0f / 255.0f, 0.0f, 1.0f, 64.0f / 255.0f);
  image.at(1, 0) = glm::vec4(1.0f);
  const TextureSet textures(scene_with_texture(image));
  const glm::vec4 c = textures.sample(0, {0.25f, 0.5f});  // the centre of texel (0, 0)
  EXPECT_FLOAT_EQ(c.r, srgb_to_linear(128.0f / 255.0f));
  EXPECT_FLOAT_EQ(c.g, 0.0f);
  EXPECT_FLOAT_EQ(c.b, 1.0f);
  EXPECT_FLOAT_EQ(c.a, 64.0f / 255.0f) << "alpha is not sRGB-encoded";
  EXPECT_EQ(textures.sample(-1, {0.3f, 0.3f}), glm::vec4(1.0f)) << "no texture is white";
}

TEST(Texture, BilinearWrapsAround) {
  const TextureSet textures(scene_with_texture(checker(), false));
  // Halfway between texel centres 3 and 0 (wrapping across u = 1): the mean of 0 and 1.
  EXPECT_NEAR(textures.sample(0, {1.0f, 0.25f}).r, 0.5f, 1e-6f);
  EXPECT_NEAR(textures.sample(0, {0.0f, 0.25f}).r, 0.5f, 1e-6f);
  EXPECT_NEAR(textures.sample(0, {0.125f + 3.0f, 0.25f}).r, 0.0f, 1e-6f) << "repeat: u + 3 is u";
  EXPECT_NEAR(textures.sample(0, {0.375f - 2.0f, 0.25f}).r, 1.0f, 1e-6f);
}

TEST(Texture, WideFootprintReadsTheCoarseLevels) {
  const TextureSet textures(scene_with_texture(checker(), false));
  EXPECT_EQ(textures.levels(0), 3);  // 4×2, 2×1, 1×1
  // A footprint as wide as the texture reads the 1×1 level: the mean.
  EXPECT_NEAR(textures.sample(0, {0.1f, 0.3f}, 1.0f).r, 0.5f, 1.0f / 255.0f);
  EXPECT_NEAR(textures.mean(0).r, 0.5f, 1.0f / 255.0f);
  // A footprint under a texel reads the finest level.
  EXPECT_NEAR(textures.sample(0, {0.125f, 0.25f}, 0.01f).r, 0.0f, 1e-6f);
}

TEST(Texture, SixteenBitTexturesKeepTheirPrecision) {
  Image image(1, 1, glm::vec4(0.123456f, 0.5f, 0.75f, 1.0f));  // not a multiple of 1/255
  const TextureSet textures(scene_with_texture(image));
  EXPECT_FLOAT_EQ(textures.sample(0, {0.5f, 0.5f}).r, srgb_to_linear(0.123456f));
}

}  // namespace
}  // namespace rayfold
