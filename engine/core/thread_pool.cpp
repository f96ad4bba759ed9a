#include "engine/core/thread_pool.h"

#include <algorithm>
#include <exception>

namespace rayfold {

ThreadPool::ThreadPool(unsigned threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  workers_.reserve(threads);
  for (unsigned i = 0; i < threads; ++i) workers_.emplace_back([this] { run_worker(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& w : workers_) w.join();
}

std::future<void> ThreadPool::submit(std::function<void()> task) {
  std::packaged_task<void()> packaged(std::move(task));
  auto future = packaged.get_future();
  {
    std::lock_guard lock(mutex_);
    tasks_.push(std::move(packaged));
  }
  wake_.notify_one();
  return future;
}

void ThreadPool::parallel_for(size_t begin, size_t end, const std::function<void(size_t)>& body, size_t grain) {
  if (begin >= end) return;
  grain = std::max<size_t>(grain, 1);
  std::vector<std::future<void>> chunks;
  for (size_t start = begin; start < end; start += grain) {
    const size_t stop = std::min(end, start + grain);
    chunks.push_back(submit([&body, start, stop] {
      for (size_t i = start; i < stop; ++i) body(i);
    }));
  }
  std::exception_ptr first;
  for (auto& c : chunks) {
    try {
      c.get();
    } catch (...) {
      if (!first) first = std::current_exception();
    }
  }
  if (first) std::rethrow_exception(first);
}

void ThreadPool::run_worker() {
  for (;;) {
    std::packaged_task<void()> task;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || !tasks_.empty(); });
      if (tasks_.empty()) return;  // stopping and drained
      task = std::move(tasks_.front());
      tasks_.pop();
    }
    task();
  }
}

}  // namespace rayfold
