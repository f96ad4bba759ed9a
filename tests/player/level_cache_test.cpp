// The level cache's policy on its own: lifetimes T = L·F^ℓ counted from the last use, eviction
// of the least recently used images past the memory bound, never of the current frame's.

#include <gtest/gtest.h>

#include "player/level_cache.h"
#include "tests/support/vulkan_fixture.h"

namespace rayfold::player {
namespace {

class LevelCacheTest : public test::VulkanTest {
 protected:
  gpu::Buffer buffer(size_t bytes) {
    return gpu::Buffer(context(), bytes, vk::BufferUsageFlagBits::eStorageBuffer, gpu::MemoryUse::DeviceLocal);
  }
};

TEST_F(LevelCacheTest, LifetimesGrowByTheFactorPerLevel) {
  LevelCache cache(CacheSettings{.lifetime_frames = 20, .lifetime_growth = 4, .memory_bound = 1 << 20});
  EXPECT_DOUBLE_EQ(cache.lifetime(0), 20);
  EXPECT_DOUBLE_EQ(cache.lifetime(1), 80);
  EXPECT_DOUBLE_EQ(cache.lifetime(3), 1280);

  cache.begin_frame(1);
  cache.insert(7, 0, buffer(256));  // a leaf image
  cache.insert(8, 1, buffer(256));  // one level up
  cache.begin_frame(21);            // 20 frames after its use: still alive
  EXPECT_TRUE(cache.contains(7));
  cache.begin_frame(22);
  EXPECT_FALSE(cache.contains(7));
  EXPECT_TRUE(cache.contains(8));
  // A use renews the lifetime from that frame.
  ASSERT_NE(cache.find(8), nullptr);
  cache.begin_frame(22 + 80);
  EXPECT_TRUE(cache.contains(8));
  cache.begin_frame(22 + 81);
  EXPECT_FALSE(cache.contains(8));
  EXPECT_EQ(cache.counters().expired, 2u);
  EXPECT_EQ(cache.counters().decodes, 2u);
  EXPECT_EQ(cache.counters().hits, 1u);
  EXPECT_EQ(cache.counters().bytes, 0u);
}

TEST_F(LevelCacheTest, TheBoundEvictsTheLeastRecentlyUsedButNeverTheCurrentFrame) {
  LevelCache cache(CacheSettings{.lifetime_frames = 1000, .lifetime_growth = 4, .memory_bound = 3 * 1024});
  for (uint32_t i = 0; i < 3; ++i) {
    cache.begin_frame(i + 1);
    cache.insert(i, 0, buffer(1024));
  }
  cache.begin_frame(4);
  ASSERT_NE(cache.find(0), nullptr);  // 0 is now the most recent
  cache.insert(3, 0, buffer(1024));   // over the bound: 1 (least recently used) goes
  EXPECT_TRUE(cache.contains(0));
  EXPECT_FALSE(cache.contains(1));
  EXPECT_TRUE(cache.contains(2));
  EXPECT_EQ(cache.counters().evicted, 1u);
  EXPECT_EQ(cache.counters().bytes, 3u * 1024);

  // A frame that needs more than the bound keeps all its images and sheds everything else.
  cache.begin_frame(5);
  for (uint32_t i = 10; i < 14; ++i) cache.insert(i, 0, buffer(1024));
  for (uint32_t i = 10; i < 14; ++i) EXPECT_TRUE(cache.contains(i));
  EXPECT_EQ(cache.size(), 4u);
  EXPECT_EQ(cache.counters().peak_bytes, 4u * 1024);
}

}  // namespace
}  // namespace rayfold::player
