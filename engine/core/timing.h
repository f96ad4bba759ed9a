#pragma once
// Wall-clock durations for the figures stages report (seconds per sample, per step); never an
// input to a result, which must not depend on speed.

#include <chrono>

namespace rayfold {

// Seconds from `start` (a steady_clock reading) to now.
inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace rayfold
