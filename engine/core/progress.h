#pragma once
// A progress bar for long stages. On a terminal it redraws one line in place; otherwise
// (CI logs, pipes) it prints a plain line at every 10% so logs stay short and readable.

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace rayfold {

class ProgressBar {
 public:
  ProgressBar(std::string label, uint64_t total, std::string unit = "");
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  // Thread-safe; workers call it as units finish.
  void advance(uint64_t count = 1);
  void finish();
  // A short note drawn after the counts, e.g. "41.2 Mrays/s".
  void set_detail(std::string detail);

  uint64_t done() const { return done_; }

 private:
  void draw_locked(bool final);

  std::string label_;
  std::string unit_;
  std::string detail_;
  uint64_t total_;
  uint64_t done_ = 0;
  int last_decile_ = -1;
  bool interactive_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  std::mutex mutex_;
};

}  // namespace rayfold
