#pragma once
// Wall-clock durations for the figures stages report (seconds per sample, per step); never an
// input to a result, which must not depend on speed.

#include <chrono>

namespace rayfold {

using Clock = std::chrono::steady_clock;

// Seconds from `start` (a steady_clock reading) to now.
inline double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The same in milliseconds, for per-frame figures.
inline double milliseconds_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace rayfold
