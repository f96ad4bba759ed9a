#include "engine/infer/display_filter.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <glm/vec3.hpp>

#include "engine/core/error.h"

namespace rayfold {
RenderingMatrix filter_to_display(const RenderingMatrix& A, const PixelFilter& filter,
                                  const DisplayFilterSettings& settings, std::vector<float>* coverage) {
  const int s = settings.supersampling;
  if (s < 1 || A.image_width % s || A.image_height % s)
    throw internal_error("capture size {}x{} is not a multiple of supersampling {}", A.image_width, A.image_height, s);
  const int W = static_cast<int>(A.image_width) / s, H = static_cast<int>(A.image_height) / s;
  // Row index of every supersampled pixel, or -1.
  std::vector<int> row_of(size_t(A.image_width) * A.image_height, -1);
  for (size_t r = 0; r < A.rows(); ++r) row_of[A.row_pixel[r]] = static_cast<int>(r);

  RenderingMatrix out;
  out.image_width = W;
  out.image_height = H;
  out.texels = A.texels;
  out.row_start.push_back(0);
  if (coverage) coverage->assign(size_t(W) * H, 0.0f);

  std::map<uint32_t, double> accumulated;  // column → weight, ordered for determinism
  for (int Y = 0; Y < H; ++Y)
    for (int X = 0; X < W; ++X) {
      const PixelFootprint f = pixel_footprint(X, Y, s, filter);
      accumulated.clear();
      double covered = 0;
      for (int j = 0; j < f.size; ++j)
        for (int i = 0; i < f.size; ++i) {
          const int qx = f.first_x + i, qy = f.first_y + j;
          if (qx < 0 || qy < 0 || qx >= int(A.image_width) || qy >= int(A.image_height)) continue;
          const int r = row_of[size_t(qy) * A.image_width + qx];
          if (r < 0) continue;
          const double w = f.weight[size_t(j) * f.size + i];
          covered += w;
          for (uint32_t e = A.row_start[r]; e < A.row_start[r + 1]; ++e) accumulated[A.column[e]] += w * A.weight[e];
        }
      const double c = covered / f.total;
      if (coverage) (*coverage)[size_t(Y) * W + X] = static_cast<float>(c);
      if (c < settings.coverage_threshold || covered <= 0) continue;
      // Divide by coverage, then spread any rounding remainder so the row sums to one.
      double sum = 0;
      for (const auto& [col, w] : accumulated) sum += w;
      out.row_pixel.push_back(static_cast<uint32_t>(Y * W + X));
      for (const auto& [col, w] : accumulated) {
        out.column.push_back(col);
        out.weight.push_back(static_cast<float>(w / sum));
      }
      out.row_start.push_back(static_cast<uint32_t>(out.weight.size()));
    }
  return out;
}

Image segment_layer(const Image& layer, const Image& coverage, float threshold) {
  if (layer.width() != coverage.width() || layer.height() != coverage.height())
    throw bad_input("layer {}x{} and coverage {}x{} differ in size", layer.width(), layer.height(), coverage.width(),
                    coverage.height());
  Image out(layer.width(), layer.height());
  for (size_t i = 0; i < layer.pixel_count(); ++i) {
    const float c = coverage.pixels()[i].x;
    if (c >= threshold && c > 0) out.pixels()[i] = glm::vec4(glm::vec3(layer.pixels()[i]) / c, 1.0f);
  }
  return out;
}

}  // namespace rayfold
