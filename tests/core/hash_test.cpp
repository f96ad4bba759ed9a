#include "engine/core/hash.h"

#include <gtest/gtest.h>

namespace rayfold {

TEST(Hash, KnownXxh3Vector) {
  // XXH3_64bits("") is 0x2D06800538D394C2 per the xxHash specification.
  EXPECT_EQ(hash64({}), 0x2D06800538D394C2ull);
}

TEST(Hash, HasherSeparatesFields) {
  Hasher a, b;
  a.add("ab").add("c");
  b.add("a").add("bc");
  EXPECT_NE(a.finish(), b.finish());
  Hasher c;
  c.add("ab").add("c");
  EXPECT_EQ(a.finish(), c.finish());
  EXPECT_EQ(a.finish().hex().size(), 32u);
}

TEST(Hash, DistinguishesNumbers) {
  Hasher a, b;
  a.add(int64_t{1});
  b.add(1.0);
  EXPECT_NE(a.finish(), b.finish());
}

}  // namespace rayfold
