#include "player/navigation.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "engine/core/error.h"

namespace rayfold::player {

Navigation::Navigation(std::span<const Dimension> dimensions, const ParameterPoint& start) {
  for (const Dimension& d : dimensions) {
    samples_.push_back(static_cast<uint32_t>(d.samples));
    wraps_.push_back(d.wraps());
  }
  point_ = start.empty() ? ParameterPoint(samples_.size(), 0.0) : start;
  if (point_.size() != samples_.size())
    throw usage_error("--start has {} value{}, the space has {} dimension{}", point_.size(),
                      point_.size() == 1 ? "" : "s", samples_.size(), samples_.size() == 1 ? "" : "s");
  for (size_t d = 0; d < point_.size(); ++d)
    if (!(point_[d] >= 0 && point_[d] <= last(d)))
      throw usage_error("--start value {} of dimension {} is outside [0, {}]", point_[d], d, last(d));
}

void Navigation::select(int direction) {
  if (dimensions() == 0) return;
  const auto n = static_cast<int>(dimensions());
  selected_ = static_cast<size_t>(((static_cast<int>(selected_) + direction) % n + n) % n);
}

void Navigation::step(size_t dimension, int samples) {
  if (dimension >= dimensions()) return;
  autoplay_ = false;
  const double target = std::round(point_[dimension]) + samples;
  const double count = samples_[dimension];
  point_[dimension] =
      wraps_[dimension] ? std::fmod(std::fmod(target, count) + count, count) : std::clamp(target, 0.0, last(dimension));
}

void Navigation::drag(double dx, double dy) {
  autoplay_ = false;
  if (dimensions() > 0) point_[0] = std::clamp(point_[0] + dx * last(0), 0.0, last(0));
  if (dimensions() > 1) point_[1] = std::clamp(point_[1] - dy * last(1), 0.0, last(1));
}

void Navigation::toggle_autoplay() {
  autoplay_ = !autoplay_;
  if (!autoplay_) return;
  double sum = 0;
  int moving = 0;
  for (size_t d = 0; d < dimensions(); ++d)
    if (last(d) > 0) sum += point_[d] / last(d), ++moving;
  t_ = moving ? sum / moving : 0;
}

void Navigation::advance(double seconds) {
  if (!autoplay_) return;
  std::tie(t_, direction_) = along_diagonal(t_, direction_, seconds);
  point_ = diagonal_point(t_);
}

ParameterPoint Navigation::ahead(double seconds) const {
  return diagonal_point(along_diagonal(t_, direction_, seconds).first);
}

double Navigation::diagonal_seconds() const {
  uint32_t longest = 1;
  for (uint32_t n : samples_) longest = std::max(longest, n);
  return std::max(1.0, (longest - 1) * kSecondsPerSample);
}

std::pair<double, double> Navigation::along_diagonal(double t, double direction, double seconds) const {
  t += direction * seconds / diagonal_seconds();
  if (t > 1) t = 2 - t, direction = -1;
  if (t < 0) t = -t, direction = 1;
  return {std::clamp(t, 0.0, 1.0), direction};
}

ParameterPoint Navigation::diagonal_point(double t) const {
  ParameterPoint p(dimensions());
  for (size_t d = 0; d < dimensions(); ++d) p[d] = t * last(d);
  return p;
}

}  // namespace rayfold::player
