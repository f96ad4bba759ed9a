// The texture solver against a CPU solve of the same system (Eigen), on synthetic rendering
// matrices: accuracy, recovery of a known texture, the pyramidal fill of occluded texels, the
// range penalty, both solution paths, chunked matrices and determinism. Every case runs the CG
// iteration both ways: as compute shaders on the Vulkan device and on the host's cores.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <iostream>

#include <gtest/gtest.h>
#include <Eigen/Sparse>
#include <glm/common.hpp>

#include "engine/core/error.h"
#include "engine/infer/display_filter.h"
#include "engine/infer/least_squares.h"
#include "engine/infer/regularized_system.h"
#include "tests/support/synthetic_matrix.h"
#include "tests/support/vulkan_fixture.h"

namespace rayfold {
namespace {

// Solves on lavapipe with validation on, the iteration where the parameter says.
class Solve : public test::VulkanTest, public ::testing::WithParamInterface<SolveDevice> {
 protected:
  SolveSettings here(SolveSettings s) const {
    s.device = GetParam();
    return s;
  }
  SolveResult solve(const RegularizedSystem& system, const SolveSettings& s) {
    return checked(solve_system(context(), system, here(s)));
  }
  SolveResult solve(const RenderingMatrix& a, std::span<const glm::vec3> b, const SolveSettings& s,
                    std::span<const glm::vec3> initial = {}) {
    return checked(solve_textures(context(), a, b, here(s), initial));
  }
  SolveResult solve(std::span<const Observation> views, const SolveSettings& s) {
    return checked(solve_textures(context(), views, here(s)));
  }

 private:
  SolveResult checked(SolveResult r) const {
    EXPECT_EQ(r.on_host, GetParam() == SolveDevice::Host);
    return r;
  }
};

std::string device_name(const ::testing::TestParamInfo<SolveDevice>& info) {
  return info.param == SolveDevice::Host ? "Host" : "Vulkan";
}

// x minimising ‖M·x − rhs‖² in double by a sparse Cholesky factorization of MᵀM.
std::vector<glm::dvec3> cpu_reference(const RegularizedSystem& system) {
  const SparseMatrix& m = system.matrix;
  std::vector<Eigen::Triplet<double>> triplets;
  for (uint32_t r = 0; r < m.rows; ++r)
    for (uint32_t e = m.row_start[r]; e < m.row_start[r + 1]; ++e) triplets.emplace_back(r, m.column[e], m.value[e]);
  Eigen::SparseMatrix<double> a(m.rows, m.columns);
  a.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::MatrixXd b(m.rows, 3);
  for (uint32_t r = 0; r < m.rows; ++r)
    for (int c = 0; c < 3; ++c) b(r, c) = system.rhs[r][c];
  const Eigen::SparseMatrix<double> normal = a.transpose() * a;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
  EXPECT_EQ(solver.info(), Eigen::Success);
  const Eigen::MatrixXd x = solver.solve(Eigen::MatrixXd(a.transpose() * b));
  std::vector<glm::dvec3> out(m.columns);
  for (uint32_t i = 0; i < m.columns; ++i) out[i] = glm::dvec3(x(i, 0), x(i, 1), x(i, 2));
  return out;
}

// max over channels of ‖x − reference‖ / ‖reference‖.
double relative_error(std::span<const glm::vec3> x, std::span<const glm::dvec3> reference) {
  glm::dvec3 diff(0.0), norm(0.0);
  for (size_t i = 0; i < x.size(); ++i) {
    const glm::dvec3 d = glm::dvec3(x[i]) - reference[i];
    diff += d * d;
    norm += reference[i] * reference[i];
  }
  return std::max({std::sqrt(diff.x / norm.x), std::sqrt(diff.y / norm.y), std::sqrt(diff.z / norm.z)});
}

std::vector<glm::dvec3> widen(std::span<const glm::vec3> x) { return {x.begin(), x.end()}; }

double max_abs_difference(std::span<const glm::vec3> a, std::span<const glm::vec3> b) {
  double worst = 0.0;
  for (size_t i = 0; i < a.size(); ++i)
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double{a[i][c]} - b[i][c]));
  return worst;
}

bool bit_identical(std::span<const glm::vec3> a, std::span<const glm::vec3> b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size_bytes()) == 0;
}

void report(const char* what, const SolveResult& r) {
  std::cout << "[ solve    ] " << what << ": " << r.iterations << " iterations, " << r.range_passes
            << " range passes, relative residual " << r.relative_residual
            << (r.used_normal_matrix ? " (AᵀA)" : " (CGLS)") << "\n";
}

// A 16×16 texture with its full chain (341 texels) seen through trilinear samples of random
// positions and levels, with colours that no texture reproduces exactly.
struct TrilinearCase {
  RenderingMatrix a = test::random_samples(16, 1500, 0.0f, 3.5f, 7);
  std::vector<glm::vec3> b = test::random_texture(static_cast<uint32_t>(a.rows()), 0.0f, 1.0f, 8);
};

SolveSettings exact_settings(SolvePath path) {
  return {.max_iterations = 2000, .tolerance = 1e-6f, .pyramid_weight = 0.01f, .range = false, .path = path};
}

TEST_P(Solve, DeviceCglsEqualsCpuReference) {
  const TrilinearCase problem;
  const RegularizedSystem system = build_regularized_system(std::array{Observation{&problem.a, problem.b}}, 0.01f);
  const SolveResult result = solve(system, exact_settings(SolvePath::Cgls));
  report("CGLS vs Eigen", result);
  EXPECT_FALSE(result.used_normal_matrix);
  EXPECT_LE(result.relative_residual, 1e-5);
  const double error = relative_error(result.texels, cpu_reference(system));
  std::cout << "[ solve    ] relative error vs Eigen LDLT: " << error << "\n";
  EXPECT_LE(error, 1e-4);
}

TEST_P(Solve, NormalMatrixPathEqualsCpuReferenceAndCgls) {
  const TrilinearCase problem;
  const RegularizedSystem system = build_regularized_system(std::array{Observation{&problem.a, problem.b}}, 0.01f);
  const SolveResult normal = solve(system, exact_settings(SolvePath::NormalMatrix));
  const SolveResult cgls = solve(system, exact_settings(SolvePath::Cgls));
  report("AᵀA vs Eigen", normal);
  EXPECT_TRUE(normal.used_normal_matrix);
  const double error = relative_error(normal.texels, cpu_reference(system));
  const double agreement = relative_error(normal.texels, widen(cgls.texels));
  std::cout << "[ solve    ] AᵀA relative error vs Eigen: " << error << ", vs CGLS: " << agreement << "\n";
  EXPECT_LE(error, 1e-4);
  EXPECT_LE(agreement, 1e-4);
}

TEST_P(Solve, PathFollowsTheRowsToTexelsHeuristic) {
  // 341 texels: 1500 data rows (+ 340 pyramidal) make 2·rows > 4·texels, 100 rows do not.
  SolveSettings settings{.max_iterations = 5, .path = SolvePath::Auto};
  const TrilinearCase many;
  EXPECT_TRUE(solve(many.a, many.b, settings).used_normal_matrix);
  const RenderingMatrix few = test::random_samples(16, 100, 0.0f, 3.5f, 3);
  EXPECT_FALSE(solve(few, test::render(few, test::random_texture(341, 0, 1, 4)), settings).used_normal_matrix);
}

// Display-filtered rows (a supersampled view combined by the pixel filter) hold tens of entries:
// building AᵀA would cost more than the CGLS steps it saves, whatever the rows-to-texels ratio.
TEST_P(Solve, PathTakesCglsForDisplayFilteredRows) {
  const RenderingMatrix fine = test::floor_view(16, 64, 48, 0.5f, 3.0f);
  const RenderingMatrix a = filter_to_display(fine, PixelFilter{}, {.supersampling = 2, .coverage_threshold = 0.5f});
  const RegularizedSystem system =
      build_regularized_system(std::array{Observation{&a, test::render(a, test::random_texture(341, 0, 1, 5))}}, 0.01f);
  ASSERT_GT(2 * system.matrix.rows, 4 * size_t{system.matrix.columns}) << "the thesis's rule would take AᵀA";
  ASSERT_GT(system.matrix.nonzeros(), 8 * system.matrix.rows) << "the rows are not long";
  SolveSettings settings{.max_iterations = 5, .path = SolvePath::Auto};
  EXPECT_FALSE(solve(system, settings).used_normal_matrix);
}

TEST_P(Solve, RecoversAFullyObservedTrilinearTexture) {
  // Four trilinear samples near the centre of every texel of every level: A alone determines x.
  const RenderingMatrix a = test::texel_centre_samples(16, 4, 11);
  const std::vector<glm::vec3> truth = test::random_texture(341, 0.05f, 0.95f, 12);
  for (SolvePath path : {SolvePath::Cgls, SolvePath::NormalMatrix}) {
    const SolveResult result =
        solve(a, test::render(a, truth),
              {.max_iterations = 1000, .tolerance = 1e-6f, .pyramid_weight = 0.0f, .path = path});
    report("trilinear recovery", result);
    const double error = max_abs_difference(result.texels, truth);
    std::cout << "[ solve    ] largest texel error: " << error << "\n";
    EXPECT_LE(error, 1e-3);
  }
}

TEST_P(Solve, RecoversABilinearTextureAndDefinesItsCoarseLevels) {
  // Samples on level 0 only; a weak pyramid defines the unobserved coarser levels.
  const RenderingMatrix a = test::random_samples(16, 8 * 256, 0.0f, 0.0f, 21);
  const std::vector<glm::vec3> truth = test::random_texture(341, 0.05f, 0.95f, 22);
  const SolveResult result =
      solve(a, test::render(a, truth), {.max_iterations = 1000, .tolerance = 1e-6f, .pyramid_weight = 1e-4f});
  report("bilinear recovery", result);
  const double error = max_abs_difference(std::span(result.texels).first(256), std::span(truth).first(256));
  std::cout << "[ solve    ] largest level-0 texel error: " << error << "\n";
  EXPECT_LE(error, 1e-3);
  for (const glm::vec3& t : result.texels) EXPECT_TRUE(std::isfinite(t.x + t.y + t.z));
}

// The 2×2 box average of level `level` at texel (x, y) of the next level.
glm::vec3 box_of_finer(const TexelLayout& layout, std::span<const glm::vec3> x, uint32_t level, uint32_t cx,
                       uint32_t cy) {
  glm::vec3 sum(0.0f);
  for (uint32_t j = 0; j < 2; ++j)
    for (uint32_t i = 0; i < 2; ++i) sum += x[layout.column(level, 2 * cx + i, 2 * cy + j)];
  return sum / 4.0f;
}

TEST_P(Solve, PyramidDefinesTexelsOfAHalfOccludedObject) {
  // Trilinear samples cover only the left half (u < ½) of a smooth texture.
  const RenderingMatrix a = test::random_samples(16, 4000, 0.0f, 1.0f, 31, 0.5f);
  const TexelLayout& layout = a.texels;
  std::vector<glm::vec3> truth(layout.texel_count());
  for (uint32_t level = 0; level < layout.levels; ++level)
    for (uint32_t y = 0; y < layout.level_height(level); ++y)
      for (uint32_t x = 0; x < layout.level_width(level); ++x) {
        const float u = (x + 0.5f) / layout.level_width(level), v = (y + 0.5f) / layout.level_height(level);
        truth[layout.column(level, x, y)] = glm::vec3(0.5f + 0.2f * u, 0.4f + 0.2f * v, 0.6f);
      }
  const SolveResult result = solve(a, test::render(a, truth), SolveSettings{});
  report("half occluded", result);
  EXPECT_LE(result.relative_residual, 1e-4);
  double coarse_vs_box = 0.0, unseen_error = 0.0;
  for (uint32_t level = 0; level < layout.levels; ++level)
    for (uint32_t y = 0; y < layout.level_height(level); ++y)
      for (uint32_t x = 0; x < layout.level_width(level); ++x) {
        const glm::vec3 t = result.texels[layout.column(level, x, y)];
        ASSERT_TRUE(std::isfinite(t.x + t.y + t.z));
        // Unseen texels hold colours near the texture's, not the zero they started from.
        if (level == 0 && x >= 8)
          for (int c = 0; c < 3; ++c)
            unseen_error = std::max(unseen_error, double{std::abs(t[c] - truth[layout.column(0, x, y)][c])});
        if (level > 0)
          for (int c = 0; c < 3; ++c)
            coarse_vs_box = std::max(coarse_vs_box,
                                     double{std::abs(t[c] - box_of_finer(layout, result.texels, level - 1, x, y)[c])});
      }
  std::cout << "[ solve    ] unseen level-0 texels off the truth by ≤ " << unseen_error
            << ", coarse levels off the box-filtered finer level by ≤ " << coarse_vs_box << "\n";
  EXPECT_LE(unseen_error, 0.15);
  EXPECT_LE(coarse_vs_box, 0.05);
}

// A view of a quarter of a 32×32 texture leaves most texels to the pyramid: CG iterates on the held
// ones only and the rest follow in closed form, yet every texel is the whole system's minimiser.
TEST_P(Solve, TexelsNoRowReachesFollowThePyramidAtTheWholeSystemsMinimiser) {
  const RenderingMatrix a = test::random_samples(32, 3000, 0.0f, 1.5f, 41, 0.25f);
  const std::vector<glm::vec3> b = test::random_texture(static_cast<uint32_t>(a.rows()), 0.0f, 1.0f, 42);
  const Observation view{&a, b};
  const RegularizedSystem system = build_regularized_system(std::span(&view, 1), 0.01f);
  const std::vector<uint8_t> held = held_texels(system);
  const size_t held_count = size_t(std::count(held.begin(), held.end(), uint8_t{1}));
  std::cout << "[ solve    ] " << held_count << " of " << held.size() << " texels held\n";
  EXPECT_LT(held_count, held.size() / 2);
  for (uint32_t e = 0; e < system.matrix.row_start[system.data_rows]; ++e)
    ASSERT_TRUE(held[system.matrix.column[e]]) << "a texel a data row reads";
  const SolveResult result = solve(system, exact_settings(SolvePath::Cgls));
  report("quarter seen", result);
  EXPECT_LE(relative_error(result.texels, cpu_reference(system)), 1e-4);
}

// ‖M·x − rhs‖² of the regularized system: the data and pyramidal terms.
double objective(const RegularizedSystem& system, std::span<const glm::vec3> x) {
  const std::vector<glm::dvec3> mx = multiply(system.matrix, x);
  double sum = 0.0;
  for (size_t r = 0; r < mx.size(); ++r) {
    const glm::dvec3 d = mx[r] - glm::dvec3(system.rhs[r]);
    sum += d.x * d.x + d.y * d.y + d.z * d.z;
  }
  return sum;
}

TEST_P(Solve, RangePenaltyKeepsTexelsInUnitInterval) {
  // Targets rendered from a texture reaching beyond [0,1] pull the unconstrained solve out of range.
  const RenderingMatrix a = test::texel_centre_samples(16, 4, 41);
  const std::vector<glm::vec3> truth = test::random_texture(341, -0.3f, 1.3f, 42);
  const std::vector<glm::vec3> b = test::render(a, truth);
  const auto worst_violation = [](std::span<const glm::vec3> x) {
    double worst = 0.0;
    for (const glm::vec3& t : x)
      for (int c = 0; c < 3; ++c) worst = std::max({worst, double{t[c]} - 1.0, -double{t[c]}});
    return worst;
  };
  const SolveResult free = solve(a, b, {.range = false});
  const SolveResult ranged = solve(a, b, {.range = true});
  report("range off", free);
  report("range on", ranged);
  std::cout << "[ solve    ] worst range violation: " << worst_violation(free.texels) << " off, "
            << worst_violation(ranged.texels) << " on\n";
  EXPECT_GE(worst_violation(free.texels), 0.25);
  EXPECT_LE(worst_violation(ranged.texels), 0.05);
  EXPECT_GT(ranged.range_passes, 1);
  // Loose passes while the penalty grows, but the last one meets the tolerance (1e-4 by default).
  EXPECT_LE(ranged.relative_residual, 1e-4 * 1.01);
  // The clamped truth costs no penalty, so the penalized optimum fits at least as well as it does.
  std::vector<glm::vec3> clamped = truth;
  for (glm::vec3& t : clamped) t = glm::clamp(t, 0.0f, 1.0f);
  const Observation view{&a, b};
  const RegularizedSystem system = build_regularized_system(std::span(&view, 1), SolveSettings{}.pyramid_weight);
  std::cout << "[ solve    ] objective: " << objective(system, ranged.texels) << " range on, "
            << objective(system, clamped) << " clamped truth\n";
  EXPECT_LE(objective(system, ranged.texels), objective(system, clamped) * (1.0 + 1e-3));
}

// Chunks are how the Vulkan path fits a matrix in storage bindings; the host has none.
class SolveOnVulkan : public test::VulkanTest {};

TEST_F(SolveOnVulkan, ChunkedMatricesGiveBitIdenticalSolves) {
  const TrilinearCase problem;
  for (SolvePath path : {SolvePath::Cgls, SolvePath::NormalMatrix}) {
    SolveSettings settings{.path = path, .device = SolveDevice::Vulkan};
    const SolveResult whole = solve_textures(context(), problem.a, problem.b, settings);
    settings.matrix_chunk_bytes = 64 << 10;  // the widest slice of AᵀA (~50 KiB) fits; several chunks a matrix
    const SolveResult chunked = solve_textures(context(), problem.a, problem.b, settings);
    EXPECT_TRUE(bit_identical(whole.texels, chunked.texels));
    EXPECT_EQ(whole.iterations, chunked.iterations);
  }
}

// The range passes' first, unpenalized pass stops at a looser tolerance: when it finds nothing out
// of range, one more pass still brings the solve to the tolerance asked for.
TEST_P(Solve, ALooseFirstRangePassThatFindsNothingIsFinishedToTheTolerance) {
  const RenderingMatrix a = test::texel_centre_samples(16, 4, 51);
  const std::vector<glm::vec3> truth = test::random_texture(a.texels.texel_count(), 0.3f, 0.7f, 52);
  const SolveSettings settings{.max_iterations = 2000, .tolerance = 1e-6f, .range = true};
  const SolveResult result = solve(a, test::render(a, truth), settings);
  report("in range", result);
  EXPECT_EQ(result.range_passes, 2);
  EXPECT_LE(result.relative_residual, 2e-6);
}

// A layer's tolerance scale multiplies the stopping point: ten times looser stops in fewer steps
// with a residual between the two tolerances; a scale below 1 is refused.
TEST_P(Solve, AToleranceScaleLoosensTheStopByItsFactor) {
  const TrilinearCase problem;
  const SolveSettings tight{.max_iterations = 2000, .tolerance = 1e-4f, .range = false};
  SolveSettings loose = tight;
  loose.tolerance_scale = glm::vec3(10.0f);
  const SolveResult t = solve(problem.a, problem.b, tight);
  const SolveResult l = solve(problem.a, problem.b, loose);
  report("tight", t);
  report("scaled by 10", l);
  EXPECT_LE(t.relative_residual, 1.01e-4);
  EXPECT_GT(l.relative_residual, 1e-4);
  EXPECT_LE(l.relative_residual, 1.01e-3);  // recomputed at the result: float rounding of the tracked one
  EXPECT_LT(l.iterations, t.iterations);
  loose.tolerance_scale = glm::vec3(1.0f, 0.5f, 1.0f);
  EXPECT_THROW(solve(problem.a, problem.b, loose), Error);
}

TEST(LayerToleranceScale, IsTheFourthRootOfTheImageOverTheLayer) {
  // Σb² of the image 16, 1, 0.5 and of the layer 1, 1, 1: a quarter of the image's norm in red,
  // all of it in green, and a layer brighter than the image in blue (a negative other layer)
  // is not solved tighter than on its own.
  const glm::vec3 s = layer_tolerance_scale({16.0, 1.0, 0.5}, {1.0, 1.0, 1.0});
  EXPECT_FLOAT_EQ(s.x, 2.0f);
  EXPECT_FLOAT_EQ(s.y, 1.0f);
  EXPECT_FLOAT_EQ(s.z, 1.0f);
  EXPECT_EQ(layer_tolerance_scale({4.0, 0.0, 0.0}, {0.0, 0.0, 0.0}), glm::vec3(1.0f));  // a black layer
}

TEST_P(Solve, TwoSolvesAreBitIdentical) {
  const TrilinearCase problem;
  for (SolvePath path : {SolvePath::Cgls, SolvePath::NormalMatrix}) {
    const SolveResult first = solve(problem.a, problem.b, {.path = path});
    const SolveResult second = solve(problem.a, problem.b, {.path = path});
    EXPECT_TRUE(bit_identical(first.texels, second.texels));
    EXPECT_EQ(first.iterations, second.iterations);
  }
}

TEST_P(Solve, WarmStartFromTheSolutionNeedsFewIterations) {
  const TrilinearCase problem;
  const SolveResult cold = solve(problem.a, problem.b, {.range = false});
  const SolveResult warm = solve(problem.a, problem.b, {.range = false}, cold.texels);
  report("cold", cold);
  report("warm", warm);
  EXPECT_LE(warm.iterations, 2);
  EXPECT_LE(max_abs_difference(warm.texels, cold.texels), 1e-4);
}

TEST_P(Solve, WarmStartFromANeighbouringSolutionReachesTheColdMinimiser) {
  // A neighbouring sample: the same texture seen through another set of samples, with other
  // targets. Started from the first problem's solution, CG must end where a cold start does.
  const TrilinearCase first;
  const RenderingMatrix a = test::random_samples(16, 1500, 0.0f, 3.5f, 61);
  const std::vector<glm::vec3> b = test::random_texture(static_cast<uint32_t>(a.rows()), 0.0f, 1.0f, 62);
  const SolveSettings exact{.max_iterations = 2000, .tolerance = 1e-6f, .range = false};
  const SolveResult neighbour = solve(first.a, first.b, exact);
  const SolveResult cold = solve(a, b, exact);
  const SolveResult warm = solve(a, b, exact, neighbour.texels);
  const double difference = relative_error(warm.texels, widen(cold.texels));
  std::cout << "[ solve    ] warm from a neighbour: " << warm.iterations << " iterations against " << cold.iterations
            << " cold, relative difference " << difference << "\n";
  EXPECT_LE(difference, 1e-4);
  EXPECT_LE(warm.relative_residual, 1e-6);
}

TEST_P(Solve, WarmStartOffTheMinimisersScaleIsShrunkAlongItself) {
  // A start 30 times the minimiser is 29 times its norm away: shrunk along itself to the best
  // multiple (≈ 1/30), it lands next to the minimiser. A start pointing against the data is
  // shrunk to zero: the cold start.
  const TrilinearCase problem;
  const SolveResult cold = solve(problem.a, problem.b, {.range = false});
  std::vector<glm::vec3> far = cold.texels, against = cold.texels;
  for (glm::vec3& t : far) t *= 30.0f;
  for (glm::vec3& t : against) t *= -1.0f;
  const SolveResult from_far = solve(problem.a, problem.b, {.range = false}, far);
  const SolveResult from_against = solve(problem.a, problem.b, {.range = false}, against);
  report("cold", cold);
  report("from 30× the minimiser", from_far);
  report("from minus the minimiser", from_against);
  EXPECT_LE(from_far.iterations, 2);
  EXPECT_LE(max_abs_difference(from_far.texels, cold.texels), 1e-4);
  EXPECT_EQ(from_against.iterations, cold.iterations);
  EXPECT_LE(max_abs_difference(from_against.texels, cold.texels), 1e-6);
}

TEST_P(Solve, LevelZeroAloneIsHeldByAuxiliaryCoarserLevels) {
  // A bilinear view reads level 0 only and sees the left half of a smooth texture. The solve
  // adds the coarser levels as unknowns no row reads, so the pyramidal term carries the seen
  // half's colours into the unseen half instead of leaving it at the zero CG starts from.
  RenderingMatrix a = test::random_samples(16, 600, 0.0f, 0.0f, 71, 0.5f);
  a.texels.levels = 1;
  a.texels.level_offset.resize(1);
  std::vector<glm::vec3> truth(a.texels.texel_count());
  for (uint32_t y = 0; y < 16; ++y)
    for (uint32_t x = 0; x < 16; ++x)
      truth[a.texels.column(0, x, y)] = glm::vec3(0.5f + 0.2f * (x + 0.5f) / 16, 0.4f + 0.2f * (y + 0.5f) / 16, 0.6f);
  const SolveResult result = solve(a, test::render(a, truth), SolveSettings{});
  report("level 0 alone", result);
  ASSERT_EQ(result.texels.size(), size_t{256});
  double seen_error = 0.0, unseen_error = 0.0;
  for (uint32_t y = 0; y < 16; ++y)
    for (uint32_t x = 0; x < 16; ++x)
      for (int c = 0; c < 3; ++c) {
        const uint32_t t = a.texels.column(0, x, y);
        double& worst = x < 7 ? seen_error : unseen_error;  // texel 7 straddles u = ½
        worst = std::max(worst, std::abs(double{result.texels[t][c]} - truth[t][c]));
      }
  std::cout << "[ solve    ] seen level-0 texels off the truth by ≤ " << seen_error << ", unseen by ≤ " << unseen_error
            << "\n";
  EXPECT_LE(seen_error, 0.02);
  EXPECT_LE(unseen_error, 0.15);
}

TEST_P(Solve, StackedViewsSolveAsOneMatrix) {
  const RenderingMatrix first = test::random_samples(16, 700, 0.0f, 3.5f, 51);
  const RenderingMatrix second = test::random_samples(16, 800, 0.0f, 3.5f, 52);
  const std::vector<glm::vec3> truth = test::random_texture(341, 0.1f, 0.9f, 53);
  const std::vector<glm::vec3> b1 = test::render(first, truth), b2 = test::render(second, truth);
  RenderingMatrix joined = first;
  for (size_t r = 0; r < second.rows(); ++r) {
    for (uint32_t e = second.row_start[r]; e < second.row_start[r + 1]; ++e) {
      joined.column.push_back(second.column[e]);
      joined.weight.push_back(second.weight[e]);
    }
    joined.row_start.push_back(static_cast<uint32_t>(joined.weight.size()));
    joined.row_pixel.push_back(static_cast<uint32_t>(joined.row_pixel.size()));
  }
  std::vector<glm::vec3> b = b1;
  b.insert(b.end(), b2.begin(), b2.end());
  const std::array views{Observation{&first, b1}, Observation{&second, b2}};
  const SolveResult stacked = solve(views, SolveSettings{});
  const SolveResult single = solve(joined, b, SolveSettings{});
  EXPECT_TRUE(bit_identical(stacked.texels, single.texels));
}

INSTANTIATE_TEST_SUITE_P(Devices, Solve, ::testing::Values(SolveDevice::Vulkan, SolveDevice::Host), device_name);

TEST_F(SolveOnVulkan, HostAndDeviceReachTheSameMinimiser) {
  // The same iteration in another arithmetic order: both paths, range passes included, end at
  // the same texture within 1e-4 of it (relative, per channel).
  const TrilinearCase problem;
  for (SolvePath path : {SolvePath::Cgls, SolvePath::NormalMatrix}) {
    const SolveSettings settings{.max_iterations = 2000, .tolerance = 1e-6f, .path = path};
    SolveSettings on_device = settings, on_host = settings;
    on_device.device = SolveDevice::Vulkan;
    on_host.device = SolveDevice::Host;
    const SolveResult device = solve_textures(context(), problem.a, problem.b, on_device);
    const SolveResult host = solve_textures(context(), problem.a, problem.b, on_host);
    EXPECT_FALSE(device.on_host);
    EXPECT_TRUE(host.on_host);
    EXPECT_EQ(host.range_passes, device.range_passes);
    const double difference = relative_error(host.texels, widen(device.texels));
    std::cout << "[ solve    ] host vs device (" << (path == SolvePath::Cgls ? "CGLS" : "AᵀA")
              << "): relative difference " << difference << ", " << host.iterations << " vs " << device.iterations
              << " iterations\n";
    EXPECT_LE(difference, 1e-4);
  }
}

TEST(RegularizedSystem, RejectsViewsThatDisagree) {
  const RenderingMatrix a = test::random_samples(16, 10, 0.0f, 1.0f, 1);
  const RenderingMatrix other = test::random_samples(8, 10, 0.0f, 1.0f, 1);
  const std::vector<glm::vec3> b(10), short_b(9);
  const auto kind = [](auto&& call) {
    try {
      call();
    } catch (const Error& e) {
      return e.kind();
    }
    return ErrorKind::Internal;
  };
  EXPECT_EQ(kind([&] { build_regularized_system(std::array{Observation{&a, short_b}}, 0.01f); }), ErrorKind::BadInput);
  EXPECT_EQ(kind([&] {
              build_regularized_system(std::array{Observation{&a, b}, Observation{&other, b}}, 0.01f);
            }),
            ErrorKind::BadInput);
  RenderingMatrix bad = a;
  bad.column[0] = 341;
  EXPECT_EQ(kind([&] { build_regularized_system(std::array{Observation{&bad, b}}, 0.01f); }), ErrorKind::BadInput);
}

TEST(RegularizedSystem, PyramidRowsAreBilinearProlongation) {
  // Halving levels: the 3:1 stencil, clamped at the edges.
  const ProlongationTap inner = prolongation_tap(3, 8, 4);  // centre 3.5/2 − ½ = 1.25 coarse texels
  EXPECT_EQ(inner.index[0], 1u);
  EXPECT_EQ(inner.index[1], 2u);
  EXPECT_FLOAT_EQ(inner.weight[0], 0.75f);
  EXPECT_FLOAT_EQ(inner.weight[1], 0.25f);
  const ProlongationTap edge = prolongation_tap(0, 8, 4);
  EXPECT_EQ(edge.index[0], 0u);
  EXPECT_EQ(edge.index[1], 0u);
  // Every pyramidal row sums to zero, so constant textures cost nothing, and has weight
  // √(λ·rows/texels) on its own texel.
  const RenderingMatrix a = test::random_samples(16, 682, 0.0f, 1.0f, 2);
  const std::vector<glm::vec3> b(682);
  const RegularizedSystem system = build_regularized_system(std::array{Observation{&a, b}}, 0.5f);
  EXPECT_EQ(system.matrix.rows, 682u + 340u);
  for (uint32_t r = system.data_rows; r < system.matrix.rows; ++r) {
    double sum = 0.0;
    for (uint32_t e = system.matrix.row_start[r]; e < system.matrix.row_start[r + 1]; ++e)
      sum += system.matrix.value[e];
    EXPECT_NEAR(sum, 0.0, 1e-6);
    EXPECT_FLOAT_EQ(system.matrix.value[system.matrix.row_start[r]], 1.0f);
  }
}

}  // namespace
}  // namespace rayfold
