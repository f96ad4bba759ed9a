#include "engine/core/progress.h"

#include <unistd.h>

#include <cstdio>

#include "engine/core/log.h"

namespace rayfold {

ProgressBar::ProgressBar(std::string label, uint64_t total, std::string unit)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      interactive_(isatty(STDERR_FILENO) != 0 && log::level() <= log::Level::Info),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressBar::~ProgressBar() { finish(); }

void ProgressBar::advance(uint64_t count) {
  std::lock_guard lock(mutex_);
  done_ += count;
  draw_locked(false);
}

void ProgressBar::finish() {
  std::lock_guard lock(mutex_);
  if (finished_) return;
  finished_ = true;
  draw_locked(true);
}

void ProgressBar::set_detail(std::string detail) {
  std::lock_guard lock(mutex_);
  detail_ = std::move(detail);
}

void ProgressBar::draw_locked(bool final) {
  using namespace std::chrono;
  const auto now = steady_clock::now();
  const double seconds = duration<double>(now - start_).count();
  const double fraction = total_ ? static_cast<double>(done_) / static_cast<double>(total_) : 1.0;
  const std::string unit = unit_.empty() ? "" : " " + unit_;

  if (interactive_) {
    if (!final && now - last_draw_ < milliseconds(100)) return;
    last_draw_ = now;
    constexpr int width = 30;
    const int filled = static_cast<int>(fraction * width);
    std::string bar(filled, '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r%s [%s] %llu/%llu%s %.1fs %s\033[K", label_.c_str(), bar.c_str(),
                 static_cast<unsigned long long>(done_), static_cast<unsigned long long>(total_), unit.c_str(), seconds,
                 detail_.c_str());
    if (final) std::fputc('\n', stderr);
    std::fflush(stderr);
    return;
  }
  const int decile = static_cast<int>(fraction * 10);
  if (decile == last_decile_ && !final) return;
  if (final && decile == last_decile_ && done_ == total_) return;
  last_decile_ = decile;
  log::info("{}: {}/{}{} ({:.0f}%, {:.1f}s){}", label_, done_, total_, unit, fraction * 100, seconds,
            detail_.empty() ? "" : ", " + detail_);
}

}  // namespace rayfold
