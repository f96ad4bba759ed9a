#include "engine/core/thread_pool.h"

#include <atomic>
#include <numeric>
#include <stdexcept>

#include <gtest/gtest.h>

namespace rayfold {

TEST(ThreadPool, ParallelForVisitsEveryIndexOnce) {
  ThreadPool pool(3);
  std::vector<int> visits(1000, 0);
  pool.parallel_for(
      0, visits.size(), [&](size_t i) { visits[i] += 1; }, 7);
  EXPECT_EQ(std::accumulate(visits.begin(), visits.end(), 0), 1000);
  EXPECT_EQ(*std::min_element(visits.begin(), visits.end()), 1);
}

TEST(ThreadPool, RethrowsAfterAllChunksFinish) {
  ThreadPool pool(2);
  std::atomic<int> done{0};
  EXPECT_THROW(pool.parallel_for(0, 100,
                                 [&](size_t i) {
                                   if (i == 13) throw std::runtime_error("boom");
                                   ++done;
                                 }),
               std::runtime_error);
  EXPECT_EQ(done.load(), 99);
}

}  // namespace rayfold
