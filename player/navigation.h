#pragma once
// Where rayfold-play's window viewer is in parameter space, and how keys, mouse drags and
// auto-play move it (docs/design.md, "The player"). Plain state fed input and elapsed time, with
// no window behind it, so the tests drive it without a display; window.cpp maps GLFW's events
// onto it.

#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "engine/scene/parameter_space.h"
#include "player/trajectory.h"

namespace rayfold::player {

class Navigation {
 public:
  // Starts at `start` (empty: the first sample). A start of the wrong length or outside
  // [0, samples − 1] in any dimension throws a usage Error naming --start.
  Navigation(std::span<const Dimension> dimensions, const ParameterPoint& start);

  const ParameterPoint& point() const { return point_; }
  size_t dimensions() const { return point_.size(); }
  size_t selected() const { return selected_; }  // the dimension the -/= keys move
  bool autoplaying() const { return autoplay_; }

  // The next (+1) or previous (−1) dimension becomes the selected one, round the list.
  void select(int direction);

  // Keys: whole samples, from the nearest one, round a full turn or stopping at the ends.
  // Stops auto-play; a dimension the space lacks is ignored.
  void step(size_t dimension, int samples);

  // The mouse: fractions of the window's width and height moved (y grows downwards on screen,
  // upwards in the parameter). The window's width or height spans dimensions 0 and 1's whole
  // range; both stop at the ends, full turns too. Stops auto-play.
  void drag(double dx, double dy);

  // Auto-play along the diagonal, back and forth; switched on, it joins the diagonal where the
  // point's mean position along it is.
  void toggle_autoplay();
  // Auto-play: moves `seconds` along the diagonal, turning round at its ends.
  void advance(double seconds);
  // Where auto-play will be after another `seconds`: the prefetch hint for the Player.
  ParameterPoint ahead(double seconds) const;

  // Seconds auto-play spends per sample step along the diagonal's longest dimension.
  static constexpr double kSecondsPerSample = 0.25;

 private:
  double last(size_t d) const { return samples_[d] - 1.0; }
  double diagonal_seconds() const;
  std::pair<double, double> along_diagonal(double t, double direction, double seconds) const;
  ParameterPoint diagonal_point(double t) const;

  std::vector<uint32_t> samples_;
  std::vector<bool> wraps_;
  ParameterPoint point_;
  size_t selected_ = 0;
  bool autoplay_ = false;
  double t_ = 0, direction_ = 1;  // auto-play's position along the diagonal, 0 to 1, and its way
};

}  // namespace rayfold::player
