#pragma once
// A fixed pool of worker threads. parallel_for splits an index range into chunks; results
// must not depend on which thread ran a chunk, so callers write to per-index slots.

#include <condition_variable>
#include <cstddef>
#include <functional>
#include <future>
#include <mutex>
#include <queue>
#include <thread>
#include <vector>

namespace rayfold {

class ThreadPool {
 public:
  // threads == 0 picks std::thread::hardware_concurrency().
  explicit ThreadPool(unsigned threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  unsigned size() const { return static_cast<unsigned>(workers_.size()); }

  std::future<void> submit(std::function<void()> task);

  // Calls body(i) for every i in [begin, end), grain indices per task; rethrows the first
  // exception (by index order of chunks) after all chunks finished.
  void parallel_for(size_t begin, size_t end, const std::function<void(size_t)>& body, size_t grain = 1);

 private:
  void run_worker();

  std::vector<std::thread> workers_;
  std::queue<std::packaged_task<void()>> tasks_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
};

}  // namespace rayfold
