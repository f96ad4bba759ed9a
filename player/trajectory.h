#pragma once
// Paths through parameter space (docs/design.md, "The player"). A point holds a continuous sample
// index per dimension; the player shows the nearest sample, or with --blend the two nearest
// along each dimension.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

namespace rayfold::player {

// Continuous sample index per dimension, each in [0, samples − 1].
using ParameterPoint = std::vector<double>;

// The diagonal: frame i of n at i/(n−1) of every dimension's range, so all parameters move
// together from the first sample to the last.
std::vector<ParameterPoint> diagonal_trajectory(std::span<const uint32_t> samples, size_t frames);

// Continuous sample indices separated by white space or commas ("3 1.5", "3,1.5"); none for
// anything that is not such a list. An empty text is an empty point.
std::optional<ParameterPoint> parse_point(std::string_view text);

// A trajectory file: one point per line, one continuous sample index per dimension separated by
// white space or commas; '#' starts a comment. Bad input (wrong count, out of range, not a number)
// names the file and line. With `frames` > 0 the points are resampled to that many frames by
// linear interpolation along the polyline; 0 keeps them as they are.
std::vector<ParameterPoint> load_trajectory(const std::filesystem::path& path, std::span<const uint32_t> samples,
                                            size_t frames);

// The nearest sample per dimension (halves round up), clamped to the grid.
std::vector<uint32_t> nearest_sample(const ParameterPoint& point, std::span<const uint32_t> samples);

// The up to 2^D grid samples around `point` with their multilinear weights (weights of zero
// left out), for --blend.
struct WeightedSample {
  std::vector<uint32_t> index;
  double weight = 0;
};
std::vector<WeightedSample> blend_samples(const ParameterPoint& point, std::span<const uint32_t> samples);

}  // namespace rayfold::player
