#include "engine/core/error.h"

#include <gtest/gtest.h>

namespace rayfold {

TEST(Error, MessageCarriesContextOnOneLine) {
  Error e = bad_input("mesh has no {}\nsee docs", "TEXCOORD_0");
  e.in_file("scene.glb").for_object("vase").at_sample(12);
  EXPECT_STREQ(e.what(), "mesh has no TEXCOORD_0 see docs (file 'scene.glb', object 'vase', sample 12)");
  EXPECT_EQ(e.kind(), ErrorKind::BadInput);
}

TEST(Error, InnerContextWins) {
  Error e = bad_input("x");
  e.in_file("inner.gltf").in_file("outer.json");
  EXPECT_EQ(*e.file(), "inner.gltf");
}

TEST(Error, ExitCodesAreDistinct) {
  EXPECT_EQ(exit_code(ErrorKind::Usage), 64);
  EXPECT_EQ(exit_code(ErrorKind::BadInput), 65);
  EXPECT_EQ(exit_code(ErrorKind::Device), 69);
  EXPECT_EQ(exit_code(ErrorKind::Internal), 70);
}

}  // namespace rayfold
