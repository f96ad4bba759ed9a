#pragma once
// The linear least-squares system a texture solve minimises: the rows of every view that saw
// the texture stacked (thesis eq. 3.7), then one pyramidal row per texel of every MIP level but
// the coarsest (eq. 3.9), so that ‖matrix·x − rhs‖² is the data term plus the pyramidal term.

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/infer/rendering_matrix.h"
#include "engine/infer/sparse_matrix.h"

namespace rayfold {

// One view of the texture: its rendering matrix and the target colour of each of its rows
// (the segmented gold-standard layer at the row's pixel).
struct Observation {
  const RenderingMatrix* matrix = nullptr;
  std::span<const glm::vec3> pixels;
};

struct RegularizedSystem {
  TexelLayout texels;          // the views' layout, or its full chain when they read level 0 only
  SparseMatrix matrix;         // data rows first, then pyramidal rows: row data_rows + c is texel c's
  std::vector<glm::vec3> rhs;  // a colour per row of matrix; zero on pyramidal rows
  uint32_t data_rows = 0;
};

// The pyramidal term is pyramid_weight·(N_rows/N_texels)·Σ_ℓ ‖level_ℓ − upsample(level_ℓ+1)‖²
// with N_rows the data rows of all views; the factor makes it comparable to the data term,
// which sums over pixels while the pyramid sums over texels (thesis section 3.5.3).
// Throws a BadInput error when the views disagree on the texel layout or a view's pixel count
// differs from its row count.
RegularizedSystem build_regularized_system(std::span<const Observation> views, float pyramid_weight);

// The texels a solve must iterate on, "held" ones: those the data rows read, and those the
// pyramidal rows of held texels read (their coarser neighbours), up the chain. Every other texel
// is reached by its own pyramidal row alone, and at the minimiser that row's residual vanishes
// (the pyramidal rows make the minimiser unique, and the rows reading the texel are its own and
// those of finer texels that are not held either): it is the prolongation of the next level.
std::vector<uint8_t> held_texels(const RegularizedSystem& system);

// The system over the held texels alone, columns renumbered in ascending order: every data row
// and the held texels' pyramidal rows. Its minimiser is the whole system's on those texels.
struct HeldSystem {
  SparseMatrix matrix;
  std::vector<glm::vec3> rhs;
  std::vector<uint32_t> texel;  // per column, the whole system's column
};
HeldSystem held_system(const RegularizedSystem& system, std::span<const uint8_t> held);

// The texels of x that are not held (x over the whole system's columns, held ones solved) from
// their pyramidal rows, coarse to fine; zero where a texel has none.
void fill_from_pyramid(const RegularizedSystem& system, std::span<const uint8_t> held, std::span<glm::vec3> x);

// The bilinear prolongation `upsample`: texel i of a level n_fine wide reads the next coarser
// level (n_coarse wide) at its own centre, (i + ½)·n_coarse/n_fine − ½ in coarse texels, with
// clamp-to-edge addressing; for halving levels that is the 3:1 (¾, ¼) stencil in each axis.
struct ProlongationTap {
  uint32_t index[2];
  float weight[2];
  // An index as signed: the cube's taps may lie one texel before the face (index −1).
  int64_t signed_index(int i) const { return int64_t(int32_t(index[i])); }
};
ProlongationTap prolongation_tap(uint32_t fine_index, uint32_t fine_size, uint32_t coarse_size);
// The same without the clamp, for cube maps: a tap one texel past the face's edge stays there,
// for cube_texel (engine/image/cube_map.h) to carry onto the adjacent face.
ProlongationTap cube_prolongation_tap(uint32_t fine_index, uint32_t fine_size, uint32_t coarse_size);

}  // namespace rayfold
