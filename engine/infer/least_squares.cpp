#include "engine/infer/least_squares.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/core/thread_pool.h"
#include "engine/core/timing.h"
#include "engine/infer/cgls_solver.h"
#include "engine/infer/host_cgls_solver.h"

namespace rayfold {
namespace {

void check_settings(const SolveSettings& s) {
  if (s.max_iterations < 0) throw bad_input("max_iterations {} is negative", s.max_iterations);
  if (!(s.tolerance >= 0.0f)) throw bad_input("solver tolerance {} is not ≥ 0", s.tolerance);
  if (!(s.range_weight >= 0.0f) || !std::isfinite(s.range_weight))
    throw bad_input("range weight {} is not ≥ 0", s.range_weight);
  if (!(s.range_max > 0.0f) || !std::isfinite(s.range_max)) throw bad_input("range maximum {} is not > 0", s.range_max);
  if (s.range_passes < 1) throw bad_input("range_passes {} is below 1", s.range_passes);
  if (!(s.first_pass_tolerance >= 0.0f)) throw bad_input("first pass tolerance {} is not ≥ 0", s.first_pass_tolerance);
  for (int c = 0; c < 3; ++c)
    if (!(s.tolerance_scale[c] >= 1.0f) || !std::isfinite(s.tolerance_scale[c]))
      throw bad_input("tolerance scale {} is not a finite value ≥ 1", s.tolerance_scale[c]);
}

// Grows the range penalty's active set by the channels of x outside [0,top]: weight mu[i], target
// the bound crossed. Channels stay in the set once in it, so the passes cannot cycle; one that
// came back inside is still pulled to the bound it crossed, which keeps it in range.
void grow_range_penalty(std::span<const glm::vec3> x, std::span<const float> mu, float top,
                        std::vector<glm::vec3>& weight, std::vector<glm::vec3>& target) {
  for (size_t i = 0; i < x.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      if (x[i][c] > top) {
        weight[i][c] = mu[i];
        target[i][c] = top;
      } else if (x[i][c] < 0.0f) {
        weight[i][c] = mu[i];
        target[i][c] = 0.0f;
      }
    }
}

// (MᵀM)ᵢᵢ per texel: the hold the data and the pyramid have on that texel alone.
std::vector<double> normal_diagonal(const SparseMatrix& m) {
  std::vector<double> diagonal(m.columns, 0.0);
  for (size_t e = 0; e < m.nonzeros(); ++e) diagonal[m.column[e]] += double{m.value[e]} * m.value[e];
  return diagonal;
}

// The range passes (SolveSettings::range) on either CG solver, from the scaled start y: each
// pass solves the linear problem with the penalty found so far, warm-started from the last.
template <class Solver>
void run_range_passes(Solver& solver, const SolveSettings& settings, std::span<const float> scale,
                      std::vector<glm::vec3>& y, SolveResult& result) {
  const size_t texels = y.size();
  // The range penalty μᵢ(xᵢ − tᵢ)² with μᵢ = range_weight·(MᵀM)ᵢᵢ is range_weight·(yᵢ − Dᵢtᵢ)²
  // in the scaled unknowns.
  std::vector<glm::vec3> x(texels);
  std::vector<glm::vec3> weight(texels, glm::vec3(0.0f)), target(texels, glm::vec3(0.0f)), next_weight, next_target;
  std::vector<glm::vec3> scaled_target(texels);
  const std::vector<float> mu(settings.range ? texels : 0, settings.range_weight);
  // Passes stop at first_pass_tolerance while they still find channels out of range; once one
  // finds none, the passes after it run to `tolerance`. A loose pass only has to show where the
  // texture leaves the range, and the tight passes start from where it ended.
  bool settled = !settings.range || settings.range_passes <= 1;
  bool converged = false;  // the last pass ran to `tolerance`
  for (int pass = 0; pass < settings.range_passes || !converged; ++pass) {
    const double tolerance = settled ? settings.tolerance : std::max(settings.tolerance, settings.first_pass_tolerance);
    converged = tolerance == settings.tolerance;
    const CglsSolver::Run run =
        solver.solve(y, settings.max_iterations, tolerance * glm::dvec3(settings.tolerance_scale));
    result.iterations += run.iterations;
    result.range_passes = pass + 1;
    log::debug("texture solve pass {}: {} iterations, relative residual {:.3g}", pass, run.iterations,
               run.relative_residual);
    for (size_t i = 0; i < texels; ++i) x[i] = y[i] / scale[i];
    if (!settings.range) break;
    next_weight = weight;
    next_target = target;
    grow_range_penalty(x, mu, settings.range_max, next_weight, next_target);
    const bool unchanged = next_weight == weight && next_target == target;
    if (unchanged && !converged) {  // a loose pass found nothing new: finish it
      settled = true;
      continue;
    }
    if (unchanged || pass + 1 >= settings.range_passes) break;
    // The last pass the budget allows runs to `tolerance`.
    if (pass + 2 >= settings.range_passes) settled = true;
    weight.swap(next_weight);
    target.swap(next_target);
    for (size_t i = 0; i < texels; ++i) scaled_target[i] = target[i] * scale[i];
    solver.set_penalty(weight, scaled_target);
  }
  result.relative_residual = solver.relative_residual(y);
  result.texels = std::move(x);
}

// The step s ≥ 0 along a warm start x₀ that minimises ‖s·M·x₀ − rhs‖², per channel. A
// neighbouring sample's texture holds values in texels this view sees weakly or not at all (an
// underdetermined bilinear system has no pyramid to pin them), and a start worse than zero can
// leave CG further from the minimiser after its iterations than a cold start; scaled by s it is
// never worse than zero nor than itself.
glm::vec3 warm_start_scale(const SparseMatrix& matrix, std::span<const glm::vec3> rhs, std::span<const glm::vec3> x0) {
  const std::vector<glm::dvec3> mx0 = multiply(matrix, x0);
  glm::dvec3 along(0.0), norm(0.0);
  for (size_t r = 0; r < mx0.size(); ++r) {
    along += mx0[r] * glm::dvec3(rhs[r]);
    norm += mx0[r] * mx0[r];
  }
  glm::vec3 s(0.0f);
  for (int c = 0; c < 3; ++c) s[c] = norm[c] > 0.0 ? float(std::max(0.0, along[c] / norm[c])) : 0.0f;
  return s;
}

// SolvePath::Auto. The thesis's rule, 2·rows > 4·texels, weighs one product with AᵀA against two
// with A; it holds for raw sampler rows (≤ 8 entries), but building AᵀA costs Σ (row entries)²,
// and display-filtered rows hold 20-30 entries: on the demo's stacked diffuse systems the normal
// matrix took 8.68 s for the floor where CGLS took 4.75 s, in the same iterations (docs/benchmarks.md).
bool normal_matrix_pays(const SparseMatrix& matrix) {
  constexpr uint64_t kShortRow = 8;  // entries, on average: a trilinear sample's
  return 2ull * matrix.rows > 4ull * matrix.columns && matrix.nonzeros() <= kShortRow * matrix.rows;
}

// CG with the range passes on min ‖matrix·x − rhs‖², from `initial` (one value per column) when given.
SolveResult solve_least_squares(gpu::Context& context, SparseMatrix matrix, std::span<const glm::vec3> rhs,
                                const SolveSettings& settings, std::span<const glm::vec3> initial) {
  const uint32_t texels = matrix.columns;

  // Jacobi (column) scaling: CG runs on y = D·x with M·D⁻¹, Dᵢ = √(MᵀM)ᵢᵢ, so every texel has
  // unit hold. A texel near the camera is seen by many pixels and one far along a grazing floor
  // by a sliver of one; unscaled, that spread of the diagonal stalls CG for hundreds of steps.
  const std::vector<double> diagonal = normal_diagonal(matrix);
  std::vector<float> scale(texels);  // Dᵢ
  for (uint32_t i = 0; i < texels; ++i) scale[i] = diagonal[i] > 0 ? static_cast<float>(std::sqrt(diagonal[i])) : 1.0f;

  std::vector<glm::vec3> y(texels, glm::vec3(0.0f));
  if (!initial.empty()) {  // sized by solve_system, which checked the caller's
    // Non-finite texels (a texture nothing held) start at zero.
    std::vector<glm::vec3> x0(initial.begin(), initial.end());
    for (glm::vec3& v : x0)
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) v = glm::vec3(0.0f);
    const glm::vec3 shrink = warm_start_scale(matrix, rhs, x0);
    for (size_t i = 0; i < texels; ++i) y[i] = shrink * x0[i] * scale[i];
  }
  SparseMatrix& scaled = matrix;  // scaled in place: the caller's copy is not needed again
  for (size_t e = 0; e < scaled.nonzeros(); ++e) scaled.value[e] /= scale[scaled.column[e]];

  SolveResult result;
  result.used_normal_matrix =
      settings.path == SolvePath::NormalMatrix || (settings.path == SolvePath::Auto && normal_matrix_pays(matrix));
  result.on_host =
      settings.device == SolveDevice::Host || (settings.device == SolveDevice::Auto && context.info().is_cpu());
  const CgForm form = result.used_normal_matrix ? CgForm::NormalMatrix : CgForm::LeastSquares;
  ThreadPool pool;
  if (result.on_host) {
    HostCglsSolver solver(std::move(scaled), rhs, form, pool);  // the host keeps the scaled copy
    run_range_passes(solver, settings, scale, y, result);
  } else {
    CglsSolver solver(context, scaled, rhs, form,
                      settings.matrix_chunk_bytes ? settings.matrix_chunk_bytes : context.info().max_storage_range,
                      pool);
    run_range_passes(solver, settings, scale, y, result);
  }
  return result;
}

}  // namespace

glm::vec3 layer_tolerance_scale(const glm::dvec3& image_squared, const glm::dvec3& layer_squared) {
  glm::vec3 scale(1.0f);
  for (int c = 0; c < 3; ++c)
    if (layer_squared[c] > 0.0) scale[c] = float(std::max(1.0, std::pow(image_squared[c] / layer_squared[c], 0.25)));
  return scale;
}

SolveResult solve_system(gpu::Context& context, const RegularizedSystem& system, const SolveSettings& settings,
                         std::span<const glm::vec3> initial) {
  check_settings(settings);
  const auto start = Clock::now();
  const uint32_t texels = system.matrix.columns;
  if (!initial.empty() && initial.size() != texels)
    throw bad_input("a warm start of {} texels for a texture of {}", initial.size(), texels);
  // CG iterates on the held texels only; the others, which a view's rows never reach (most of a
  // large texture's finer levels, for one view), follow from the pyramid in closed form. Their
  // pyramidal rows were most of the matrix and of every step's cost.
  const std::vector<uint8_t> held = held_texels(system);
  const size_t held_count = size_t(std::count(held.begin(), held.end(), uint8_t{1}));
  SolveResult result;
  size_t rows = system.matrix.rows, nonzeros = system.matrix.nonzeros();
  if (held_count == texels) {
    result =
        solve_least_squares(context, system.matrix, system.rhs, settings, initial);  // nothing to leave out (a copy)
  } else {
    HeldSystem reduced = held_system(system, held);
    std::vector<glm::vec3> start_held;
    if (!initial.empty())
      for (uint32_t c : reduced.texel) start_held.push_back(initial[c]);
    rows = reduced.matrix.rows, nonzeros = reduced.matrix.nonzeros();
    result = solve_least_squares(context, std::move(reduced.matrix), reduced.rhs, settings, start_held);
    std::vector<glm::vec3> x(texels, glm::vec3(0.0f));
    for (size_t i = 0; i < reduced.texel.size(); ++i) x[reduced.texel[i]] = result.texels[i];
    fill_from_pyramid(system, held, x);
    result.texels = std::move(x);
  }
  log::debug(
      "texture solve: {} of {} texels held, {} of {} rows, {} nonzeros: {} iterations in {} passes ({}) on the {}, "
      "{:.2f} s",
      held_count, texels, rows, system.matrix.rows, nonzeros, result.iterations, result.range_passes,
      result.used_normal_matrix ? "normal matrix" : "CGLS", result.on_host ? "host" : "device", seconds_since(start));
  return result;
}

SolveResult solve_textures(gpu::Context& context, std::span<const Observation> views, const SolveSettings& settings,
                           std::span<const glm::vec3> initial) {
  const RegularizedSystem system = build_regularized_system(views, settings.pyramid_weight);
  // The views' texels are the system's first columns; any coarser levels after them are the
  // pyramid's auxiliary unknowns (build_regularized_system): they start at zero and are dropped.
  const size_t seen = views.front().matrix->texels.texel_count();
  if (!initial.empty() && initial.size() != seen)
    throw bad_input("a warm start of {} texels for a texture of {}", initial.size(), seen);
  std::vector<glm::vec3> start;
  if (!initial.empty()) {
    start.assign(system.matrix.columns, glm::vec3(0.0f));
    std::copy(initial.begin(), initial.end(), start.begin());
  }
  SolveResult result = solve_system(context, system, settings, start);
  result.texels.resize(seen);
  return result;
}

SolveResult solve_textures(gpu::Context& context, const RenderingMatrix& a, std::span<const glm::vec3> b,
                           const SolveSettings& settings, std::span<const glm::vec3> initial) {
  const Observation view{&a, b};
  return solve_textures(context, std::span(&view, 1), settings, initial);
}

}  // namespace rayfold
