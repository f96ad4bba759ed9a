#include "engine/infer/display_filter.h"

#include <algorithm>
#include <cmath>

#include <glm/vec3.hpp>

#include "engine/core/error.h"
#include "engine/core/thread_pool.h"

namespace rayfold {
RenderingMatrix filter_to_display(const RenderingMatrix& A, const PixelFilter& filter,
                                  const DisplayFilterSettings& settings, std::vector<float>* coverage) {
  const int s = settings.supersampling;
  if (s < 1 || A.image_width % s || A.image_height % s)
    throw internal_error("capture size {}x{} is not a multiple of supersampling {}", A.image_width, A.image_height, s);
  const int W = static_cast<int>(A.image_width) / s, H = static_cast<int>(A.image_height) / s;
  // Row index of every supersampled pixel, or -1, and the rectangle the rows lie in.
  std::vector<int> row_of(size_t(A.image_width) * A.image_height, -1);
  int x0 = int(A.image_width), y0 = int(A.image_height), x1 = -1, y1 = -1;
  for (size_t r = 0; r < A.rows(); ++r) {
    row_of[A.row_pixel[r]] = static_cast<int>(r);
    const int x = int(A.row_pixel[r] % A.image_width), y = int(A.row_pixel[r] / A.image_width);
    x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
  }

  RenderingMatrix out;
  out.image_width = W;
  out.image_height = H;
  out.texels = A.texels;
  out.row_start.push_back(0);
  if (coverage) coverage->assign(size_t(W) * H, 0.0f);
  if (A.rows() == 0) return out;

  // Only display pixels whose window reaches a row can cover anything: the window of X spans
  // [X·s + s/2 − reach, X·s + s/2 + reach].
  const int reach = static_cast<int>(std::ceil(filter.radius() * s));
  auto first_display = [&](int lo) { return std::max(0, (lo - s / 2 - reach + s - 1) / s); };
  auto last_display = [&](int hi, int n) { return std::min(n - 1, (hi - s / 2 + reach) / s); };
  const int X0 = first_display(std::max(0, x0)), X1 = last_display(x1, W);
  const int Y0 = first_display(std::max(0, y0)), Y1 = last_display(y1, H);

  // Display rows in parallel, each into its own part, joined in row order: the same matrix
  // whatever the thread count.
  struct Part {
    std::vector<uint32_t> row_pixel, row_length, column;
    std::vector<float> weight;
  };
  std::vector<Part> parts(size_t(Y1 - Y0 + 1));
  ThreadPool pool;
  pool.parallel_for(
      size_t(Y0), size_t(Y1) + 1,
      [&](size_t y) {
        const int Y = int(y);
        Part& part = parts[y - size_t(Y0)];
        // Column → weight, summed per column in the order the entries come (as a map would),
        // through a small open-addressed table, then ordered by column: the same sums, without a
        // tree node or a sort of every entry.
        struct Contribution {
          uint32_t column;
          double weight;
        };
        std::vector<Contribution> contributions;
        std::vector<int32_t> slot_of;  // hash slot → index into contributions, −1 empty
        struct Source {
          uint32_t row;
          double weight;
        };
        std::vector<Source> sources;
        for (int X = X0; X <= X1; ++X) {
          const PixelFootprint f = pixel_footprint(X, Y, s, filter);
          // The supersampled rows under the window with their filter weights, then their entries.
          contributions.clear();
          sources.clear();
          size_t entries = 0;
          double covered = 0;
          for (int j = 0; j < f.size; ++j)
            for (int i = 0; i < f.size; ++i) {
              const int qx = f.first_x + i, qy = f.first_y + j;
              if (qx < 0 || qy < 0 || qx >= int(A.image_width) || qy >= int(A.image_height)) continue;
              const int r = row_of[size_t(qy) * A.image_width + qx];
              if (r < 0) continue;
              const double w = f.weight[size_t(j) * f.size + i];
              covered += w;
              sources.push_back({uint32_t(r), w});
              entries += A.row_start[r + 1] - A.row_start[r];
            }
          const double c = covered / f.total;
          if (coverage) (*coverage)[size_t(Y) * W + X] = static_cast<float>(c);
          if (c < settings.coverage_threshold || covered <= 0) continue;
          size_t slots = 16;
          while (slots < 2 * entries) slots *= 2;
          slot_of.assign(slots, -1);
          for (const auto& [r, w] : sources)
            for (uint32_t e = A.row_start[r]; e < A.row_start[r + 1]; ++e) {
              const uint32_t column = A.column[e];
              size_t h = (column * 2654435761u) & (slots - 1);
              while (slot_of[h] >= 0 && contributions[size_t(slot_of[h])].column != column) h = (h + 1) & (slots - 1);
              if (slot_of[h] < 0) {
                slot_of[h] = int32_t(contributions.size());
                contributions.push_back({column, w * A.weight[e]});
              } else {
                contributions[size_t(slot_of[h])].weight += w * A.weight[e];
              }
            }
          std::sort(contributions.begin(), contributions.end(),
                    [](const Contribution& a, const Contribution& b) { return a.column < b.column; });
          const size_t merged = contributions.size();
          double sum = 0;
          for (const Contribution& a : contributions) sum += a.weight;
          part.row_pixel.push_back(static_cast<uint32_t>(Y * W + X));
          part.row_length.push_back(static_cast<uint32_t>(merged));
          for (const Contribution& a : contributions) {
            part.column.push_back(a.column);
            part.weight.push_back(static_cast<float>(a.weight / sum));
          }
        }
      },
      4);
  size_t rows = 0, entries = 0;
  for (const Part& part : parts) rows += part.row_pixel.size(), entries += part.column.size();
  out.row_pixel.reserve(rows);
  out.row_start.reserve(rows + 1);
  out.column.reserve(entries);
  out.weight.reserve(entries);
  for (const Part& part : parts) {
    for (size_t i = 0; i < part.row_pixel.size(); ++i) {
      out.row_pixel.push_back(part.row_pixel[i]);
      out.row_start.push_back(out.row_start.back() + part.row_length[i]);
    }
    out.column.insert(out.column.end(), part.column.begin(), part.column.end());
    out.weight.insert(out.weight.end(), part.weight.begin(), part.weight.end());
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
