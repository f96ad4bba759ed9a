#include "player/trajectory.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "engine/core/error.h"

namespace rayfold::player {

std::vector<ParameterPoint> diagonal_trajectory(std::span<const uint32_t> samples, size_t frames) {
  std::vector<ParameterPoint> points(frames, ParameterPoint(samples.size(), 0.0));
  for (size_t i = 0; i < frames; ++i)
    for (size_t d = 0; d < samples.size(); ++d)
      points[i][d] = frames > 1 ? double(samples[d] - 1) * double(i) / double(frames - 1) : 0.0;
  return points;
}

namespace {

// Points spaced evenly along the polyline through `points` by arc length.
std::vector<ParameterPoint> resample(const std::vector<ParameterPoint>& points, size_t frames) {
  if (points.size() == 1) return std::vector<ParameterPoint>(frames, points[0]);
  std::vector<double> length(points.size(), 0.0);
  for (size_t i = 1; i < points.size(); ++i) {
    double d2 = 0;
    for (size_t d = 0; d < points[i].size(); ++d)
      d2 += (points[i][d] - points[i - 1][d]) * (points[i][d] - points[i - 1][d]);
    length[i] = length[i - 1] + std::sqrt(d2);
  }
  std::vector<ParameterPoint> out;
  size_t segment = 1;
  for (size_t f = 0; f < frames; ++f) {
    const double at = frames > 1 ? length.back() * double(f) / double(frames - 1) : 0.0;
    while (segment + 1 < points.size() && length[segment] < at) ++segment;
    const double span = length[segment] - length[segment - 1];
    const double t = span > 0 ? std::clamp((at - length[segment - 1]) / span, 0.0, 1.0) : 0.0;
    ParameterPoint p(points[0].size());
    for (size_t d = 0; d < p.size(); ++d)
      p[d] = points[segment - 1][d] + t * (points[segment][d] - points[segment - 1][d]);
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace

std::optional<ParameterPoint> parse_point(std::string_view text) {
  std::string line(text);
  std::replace(line.begin(), line.end(), ',', ' ');
  std::istringstream fields(line);
  ParameterPoint point;
  for (std::string field; fields >> field;) {
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(field, &used);
    } catch (const std::exception&) {
      return std::nullopt;
    }
    if (used != field.size() || !std::isfinite(v)) return std::nullopt;
    point.push_back(v);
  }
  return point;
}

std::vector<ParameterPoint> load_trajectory(const std::filesystem::path& path, std::span<const uint32_t> samples,
                                            size_t frames) {
  std::ifstream in(path);
  if (!in) throw bad_input("cannot read the trajectory").in_file(path.string());
  std::vector<ParameterPoint> points;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::optional<ParameterPoint> parsed = parse_point(line);
    if (!parsed) throw bad_input("line {}: '{}' is not a list of numbers", number, line).in_file(path.string());
    ParameterPoint& p = *parsed;
    if (p.empty()) continue;
    if (p.size() != samples.size())
      throw bad_input("line {}: {} values, the content has {} dimensions", number, p.size(), samples.size())
          .in_file(path.string());
    for (size_t d = 0; d < p.size(); ++d)
      if (p[d] < 0 || p[d] > double(samples[d] - 1))
        throw bad_input("line {}: {} lies outside dimension {}'s samples 0…{}", number, p[d], d, samples[d] - 1)
            .in_file(path.string());
    points.push_back(std::move(p));
  }
  if (points.empty()) throw bad_input("the trajectory holds no point").in_file(path.string());
  return frames > 0 ? resample(points, frames) : points;
}

std::vector<uint32_t> nearest_sample(const ParameterPoint& point, std::span<const uint32_t> samples) {
  std::vector<uint32_t> index(samples.size());
  for (size_t d = 0; d < samples.size(); ++d)
    index[d] = uint32_t(std::clamp(std::floor(point[d] + 0.5), 0.0, double(samples[d] - 1)));
  return index;
}

std::vector<WeightedSample> blend_samples(const ParameterPoint& point, std::span<const uint32_t> samples) {
  std::vector<WeightedSample> out{{{}, 1.0}};
  for (size_t d = 0; d < samples.size(); ++d) {
    const double x = std::clamp(point[d], 0.0, double(samples[d] - 1));
    const uint32_t lo = uint32_t(std::floor(x));
    const uint32_t hi = std::min(lo + 1, samples[d] - 1);
    const double t = x - lo;
    std::vector<WeightedSample> next;
    for (const WeightedSample& s : out) {
      for (int side = 0; side < 2; ++side) {
        const double w = s.weight * (side ? t : 1.0 - t);
        if (w <= 0 || (side && hi == lo)) continue;
        WeightedSample n = s;
        n.index.push_back(side ? hi : lo);
        n.weight = w;
        next.push_back(std::move(n));
      }
    }
    out = std::move(next);
  }
  return out;
}

}  // namespace rayfold::player
