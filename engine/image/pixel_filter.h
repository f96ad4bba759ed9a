#pragma once
// The pixel reconstruction filter shared by gold rendering, segmentation and capture: a
// separable Gaussian in display pixels, truncated at `radius`. Everything that turns
// supersampled or point samples into display pixels uses this one filter, so a coverage
// mask and a layer filtered by it divide cleanly
// (docs/design.md, "Gold rendering and segmentation").

#include <array>
#include <vector>

#include <glm/vec2.hpp>

#include "engine/image/image.h"

namespace rayfold {

class PixelFilter {
 public:
  // σ = 0.5 px truncated at 3σ: close to the thesis's antialiasing filter, 3×3 pixels wide.
  explicit PixelFilter(float sigma = 0.5f, float radius = 1.5f);

  float sigma() const { return sigma_; }
  float radius() const { return radius_; }

  // Unnormalized 1D weight at offset x from the pixel centre (0 beyond the radius).
  float weight_1d(float x) const;
  float weight(glm::vec2 offset) const { return weight_1d(offset.x) * weight_1d(offset.y); }

  // Maps a uniform u in [0,1)² to an offset distributed as the truncated Gaussian (inverse
  // CDF per axis, tabulated), so a pixel's estimate is the plain average of its own samples:
  // no splatting, hence deterministic under any thread schedule, and coverage never negative.
  glm::vec2 sample(glm::vec2 u) const;

 private:
  float sample_axis(float u) const;

  float sigma_;
  float radius_;
  static constexpr int kTable = 1024;
  std::array<float, kTable + 1> quantile_;  // offsets at u = i / kTable
};

// Weights of the supersampled pixels around one display pixel, on a window of ±radius: what every
// step from supersampled to display pixels sums (the display filter of a rendering matrix, and of
// rendered pictures below).
struct PixelFootprint {
  int first_x, first_y, size;
  std::vector<float> weight;  // size × size, row-major
  float total = 0;            // sum over the whole window (for coverage)
};
// Display pixel (X, Y) at `supersampling` supersampled pixels per display pixel and axis.
PixelFootprint pixel_footprint(int X, int Y, int supersampling, const PixelFilter& filter);

// A rendered picture at the supersampled resolution to display resolution: the filtered,
// coverage-normalized image, where `mask` marks the pixels the object covers.
Image filter_image_to_display(const Image& supersampled, const std::vector<bool>& mask, const PixelFilter& filter,
                              int supersampling);

}  // namespace rayfold
