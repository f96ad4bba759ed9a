#include "engine/infer/regularized_system.h"

#include <algorithm>
#include <cmath>

#include "engine/core/error.h"
#include "engine/image/cube_map.h"

namespace rayfold {
namespace {

bool same_layout(const TexelLayout& a, const TexelLayout& b) {
  return a.width == b.width && a.height == b.height && a.levels == b.levels && a.faces == b.faces &&
         a.level_offset == b.level_offset;
}

void append_data_rows(const Observation& view, uint32_t texel_count, RegularizedSystem& system) {
  const RenderingMatrix& a = *view.matrix;
  if (view.pixels.size() != a.rows())
    throw bad_input("a view has {} target pixels for a rendering matrix of {} rows", view.pixels.size(), a.rows());
  if (a.row_start.size() != a.rows() + 1 || a.row_start.back() != a.nonzeros() || a.column.size() != a.nonzeros())
    throw bad_input("a rendering matrix's row-compressed arrays disagree in length");
  // Checked in one sweep, then copied whole: these arrays hold tens of millions of entries.
  bool bad = false;
  for (size_t e = 0; e < a.nonzeros(); ++e) bad |= a.column[e] >= texel_count || !std::isfinite(a.weight[e]);
  if (bad)
    for (size_t r = 0; r < a.rows(); ++r)
      for (uint32_t e = a.row_start[r]; e < a.row_start[r + 1]; ++e) {
        if (a.column[e] >= texel_count)
          throw bad_input("a rendering matrix names texel {} of {}", a.column[e], texel_count);
        if (!std::isfinite(a.weight[e])) throw bad_input("a rendering matrix holds a non-finite weight in row {}", r);
      }
  for (size_t r = 0; r < a.rows(); ++r) {
    const glm::vec3 b = view.pixels[r];
    if (!std::isfinite(b.x) || !std::isfinite(b.y) || !std::isfinite(b.z))
      throw bad_input("target pixel {} is not finite", r);
  }
  SparseMatrix& m = system.matrix;
  const size_t base = m.column.size();
  if (base + a.nonzeros() > UINT32_MAX) throw internal_error("a sparse matrix of more than 2^32 entries");
  m.column.insert(m.column.end(), a.column.begin(), a.column.end());
  m.value.insert(m.value.end(), a.weight.begin(), a.weight.end());
  for (size_t r = 0; r < a.rows(); ++r) m.row_start.push_back(uint32_t(base + a.row_start[r + 1]));
  m.rows += uint32_t(a.rows());
  system.rhs.insert(system.rhs.end(), view.pixels.begin(), view.pixels.end());
}

// One row per texel of each level but the last: weight·(texel − upsample(next level) at it). On
// a cube map a tap past a face's edge reads the adjacent face, as seamless filtering does.
void append_pyramid_rows(float row_weight, RegularizedSystem& system) {
  const TexelLayout& layout = system.texels;
  SparseMatrix& m = system.matrix;
  std::vector<std::pair<uint32_t, float>> entries;
  for (uint32_t level = 0; level + 1 < layout.levels; ++level) {
    const uint32_t w = layout.level_width(level), h = layout.level_height(level);
    const uint32_t cw = layout.level_width(level + 1), ch = layout.level_height(level + 1);
    for (uint32_t face = 0; face < layout.faces; ++face)
      for (uint32_t y = 0; y < h; ++y) {
        const ProlongationTap ty = layout.faces == 1 ? prolongation_tap(y, h, ch) : cube_prolongation_tap(y, h, ch);
        for (uint32_t x = 0; x < w; ++x) {
          const ProlongationTap tx = layout.faces == 1 ? prolongation_tap(x, w, cw) : cube_prolongation_tap(x, w, cw);
          entries.clear();
          entries.emplace_back(layout.column(level, x, y, face), row_weight);
          for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 2; ++i) {
              const float weight = -row_weight * tx.weight[i] * ty.weight[j];
              if (layout.faces == 1) {
                entries.emplace_back(layout.column(level + 1, tx.index[i], ty.index[j]), weight);
              } else {
                const CubeTexel t = cube_texel(face, cw, tx.signed_index(i), ty.signed_index(j));
                entries.emplace_back(layout.column(level + 1, t.x, t.y, t.face), weight);
              }
            }
          std::sort(entries.begin(), entries.end());
          // Clamped taps land on one texel; merge them so every row lists a column once.
          for (size_t e = 0; e < entries.size(); ++e) {
            if (!m.column.empty() && m.row_start.back() < m.column.size() && m.column.back() == entries[e].first)
              m.value.back() += entries[e].second;
            else {
              m.column.push_back(entries[e].first);
              m.value.push_back(entries[e].second);
            }
          }
          m.end_row();
          system.rhs.emplace_back(0.0f);
        }
      }
  }
}

}  // namespace

ProlongationTap cube_prolongation_tap(uint32_t fine_index, uint32_t fine_size, uint32_t coarse_size) {
  const double u = (fine_index + 0.5) * coarse_size / fine_size - 0.5;
  const double base = std::floor(u);
  const float f = static_cast<float>(u - base);
  // Unclamped: one tap may lie a texel past the edge, which cube_texel carries across it.
  return {{uint32_t(int64_t(base)), uint32_t(int64_t(base) + 1)}, {1.0f - f, f}};
}

ProlongationTap prolongation_tap(uint32_t fine_index, uint32_t fine_size, uint32_t coarse_size) {
  const double u = (fine_index + 0.5) * coarse_size / fine_size - 0.5;
  const double base = std::floor(u);
  const float f = static_cast<float>(u - base);
  const auto clamp = [&](double i) { return static_cast<uint32_t>(std::clamp(i, 0.0, coarse_size - 1.0)); };
  return {{clamp(base), clamp(base + 1.0)}, {1.0f - f, f}};
}

RegularizedSystem build_regularized_system(std::span<const Observation> views, float pyramid_weight) {
  if (views.empty()) throw bad_input("a texture solve needs at least one view");
  RegularizedSystem system;
  const TexelLayout& seen = views.front().matrix->texels;
  if (seen.texel_count() == 0) throw bad_input("a texture solve over an empty texel layout");
  // Level 0 alone (bilinear and nearest filtering read nothing else) gets its coarser levels
  // back as unknowns no row reads, so that the pyramidal term holds the level-0 texels the
  // views see weakly or not at all, as it does for the filters that read them. Level 0's
  // columns come first either way.
  system.texels = seen.levels == 1 && pyramid_weight > 0.0f ? TexelLayout::full_chain(seen.width, seen.height) : seen;
  const uint32_t texel_count = system.texels.texel_count();
  system.matrix.columns = texel_count;
  // Room for every view's rows and the pyramidal ones (at most 5 entries each) up front: these
  // arrays reach hundreds of MiB, and growing them by doubling copied them over and over.
  size_t rows = texel_count, entries = 5 * size_t{texel_count};
  for (const Observation& view : views) rows += view.matrix->rows(), entries += view.matrix->nonzeros();
  system.matrix.row_start.reserve(rows + 1);
  system.matrix.column.reserve(entries);
  system.matrix.value.reserve(entries);
  system.rhs.reserve(rows);
  for (const Observation& view : views) {
    if (!same_layout(view.matrix->texels, seen)) throw bad_input("stacked views disagree on the texel layout");
    append_data_rows(view, seen.texel_count(), system);
  }
  system.data_rows = system.matrix.rows;
  if (system.data_rows == 0) throw bad_input("no view covers a single pixel of the texture");
  if (pyramid_weight < 0.0f || !std::isfinite(pyramid_weight))
    throw bad_input("pyramid weight {} is not ≥ 0", pyramid_weight);
  if (pyramid_weight > 0.0f)
    append_pyramid_rows(std::sqrt(pyramid_weight * static_cast<float>(system.data_rows) /
                                  static_cast<float>(texel_count)),
                        system);
  return system;
}

namespace {

// The pyramidal row of texel c, if it has one (the coarsest level's texels do not).
bool has_pyramid_row(const RegularizedSystem& system, uint32_t c) {
  return system.data_rows + size_t{c} < system.matrix.rows;
}

void check_pyramid_rows(const RegularizedSystem& system) {
  const size_t pyramid_rows = system.matrix.rows - system.data_rows;
  const TexelLayout& layout = system.texels;
  if (pyramid_rows != 0 && pyramid_rows != layout.level_offset.back())
    throw internal_error("{} pyramidal rows for {} texels above the coarsest level", pyramid_rows,
                         layout.level_offset.back());
}

}  // namespace

std::vector<uint8_t> held_texels(const RegularizedSystem& system) {
  check_pyramid_rows(system);
  const SparseMatrix& m = system.matrix;
  std::vector<uint8_t> held(m.columns, 0);
  for (uint32_t e = 0; e < m.row_start[system.data_rows]; ++e) held[m.column[e]] = 1;
  // Texels in column order run fine to coarse, and a pyramidal row reads its own texel and
  // coarser ones: one ascending sweep carries the marks up the chain.
  for (uint32_t c = 0; c < m.columns; ++c) {
    if (!held[c] || !has_pyramid_row(system, c)) continue;
    const uint32_t row = system.data_rows + c;
    for (uint32_t e = m.row_start[row]; e < m.row_start[row + 1]; ++e) held[m.column[e]] = 1;
  }
  return held;
}

HeldSystem held_system(const RegularizedSystem& system, std::span<const uint8_t> held) {
  const SparseMatrix& m = system.matrix;
  HeldSystem out;
  std::vector<uint32_t> renumbered(m.columns, UINT32_MAX);
  for (uint32_t c = 0; c < m.columns; ++c)
    if (held[c]) {
      renumbered[c] = uint32_t(out.texel.size());
      out.texel.push_back(c);
    }
  out.matrix.columns = uint32_t(out.texel.size());
  // Every data row is held whole (held_texels marks what they read): one renumbering sweep.
  const uint32_t data_entries = m.row_start[system.data_rows];
  out.matrix.row_start.reserve(m.rows + 1);
  out.matrix.row_start.assign(m.row_start.begin(), m.row_start.begin() + system.data_rows + 1);
  out.matrix.rows = system.data_rows;
  out.matrix.column.reserve(m.nonzeros());
  out.matrix.value.reserve(m.nonzeros());
  out.matrix.column.resize(data_entries);
  uint32_t unheld = 0;
  for (uint32_t e = 0; e < data_entries; ++e) {
    const uint32_t c = renumbered[m.column[e]];
    unheld |= c == UINT32_MAX;
    out.matrix.column[e] = c;
  }
  if (unheld) throw internal_error("a data row reads a texel that is not held");
  out.matrix.value.assign(m.value.begin(), m.value.begin() + data_entries);
  out.rhs.reserve(m.rows);
  out.rhs.assign(system.rhs.begin(), system.rhs.begin() + system.data_rows);
  for (uint32_t c : out.texel) {
    if (!has_pyramid_row(system, c)) continue;
    const uint32_t row = system.data_rows + c;
    for (uint32_t e = m.row_start[row]; e < m.row_start[row + 1]; ++e) {
      if (renumbered[m.column[e]] == UINT32_MAX)
        throw internal_error("row {} reads texel {}, which is not held", row, m.column[e]);
      out.matrix.column.push_back(renumbered[m.column[e]]);
      out.matrix.value.push_back(m.value[e]);
    }
    out.matrix.end_row();
    out.rhs.push_back(system.rhs[row]);
  }
  return out;
}

void fill_from_pyramid(const RegularizedSystem& system, std::span<const uint8_t> held, std::span<glm::vec3> x) {
  const SparseMatrix& m = system.matrix;
  // Coarse to fine: the texels a row reads besides its own are coarser, so already final.
  for (uint32_t c = m.columns; c-- > 0;) {
    if (held[c]) continue;
    if (!has_pyramid_row(system, c)) {
      x[c] = glm::vec3(0.0f);
      continue;
    }
    // own·x_c + Σ parent·x_p = 0
    const uint32_t row = system.data_rows + c;
    float own = 0.0f;
    glm::vec3 rest(0.0f);
    for (uint32_t e = m.row_start[row]; e < m.row_start[row + 1]; ++e) {
      if (m.column[e] == c) own = m.value[e];
      else rest += m.value[e] * x[m.column[e]];
    }
    x[c] = own != 0.0f ? -rest / own : glm::vec3(0.0f);
  }
}

}  // namespace rayfold
