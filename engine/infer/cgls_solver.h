#pragma once
// Conjugate gradients on the device for min ‖M·x − rhs‖² + Σ d·(x − t)², the three colour
// channels at once, each with its own step lengths (they share M, not their scalars). Two forms
// (thesis section 3.5): CGLS, a product by M and one by Mᵀ a step, or CG on the normal matrix
// MᵀM built on the CPU, one product a step. The diagonal term is the range penalty's active set.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/vector_relational.hpp>

#include "engine/gpu/buffer.h"
#include "engine/infer/device_sparse_matrix.h"
#include "engine/infer/solve_kernels.h"
#include "engine/infer/sparse_matrix.h"

namespace rayfold {

class ThreadPool;

enum class CgForm { LeastSquares, NormalMatrix };

// The stopping measure of both CG solvers: the largest per-channel ‖residual‖ / reference, from
// the squared residual norms; a channel whose reference vanishes is measured against the others'.
double worst_relative_residual(const glm::dvec3& residual_squared, const glm::dvec3& reference);

// The reference the residual is measured against: ‖Mᵀrhs + d·t‖ per channel, from Mᵀrhs and the
// penalty's weight d and target t (empty: no penalty).
glm::dvec3 reference_norms(std::span<const glm::dvec3> mt_rhs, std::span<const glm::vec3> weight,
                           std::span<const glm::vec3> target);

// The scalars of the iteration both solvers (this one and HostCglsSolver) share, per channel:
// γ = ‖z‖², the step lengths, and which channels still iterate.
class CgChannels {
 public:
  // gamma: ‖z‖² at the start; a channel already within its tolerance of reference does not iterate.
  CgChannels(const glm::dvec3& reference, const glm::dvec3& gamma, const glm::dvec3& tolerance);
  bool any_active() const { return glm::any(active_); }
  // α = γ/δ from the step's curvature δ; a channel without positive finite curvature stops (α = 0).
  glm::dvec3 step(const glm::dvec3& delta);
  // After the step: γ becomes the new ‖z‖², converged channels stop; returns β (0 where stopped).
  glm::dvec3 next(const glm::dvec3& gamma_next);
  double relative_residual() const { return worst_relative_residual(gamma_, reference_); }

 private:
  bool above_tolerance(int channel) const;

  glm::dvec3 reference_;
  glm::dvec3 gamma_;
  glm::dvec3 tolerance_;
  glm::bvec3 active_{false};
};

class CglsSolver {
 public:
  CglsSolver(gpu::Context& context, const SparseMatrix& m, std::span<const glm::vec3> rhs, CgForm form,
             uint64_t max_binding_bytes, ThreadPool& pool);

  // The diagonal term's weight d and target t per texel and channel; empty spans remove it.
  void set_penalty(std::span<const glm::vec3> weight, std::span<const glm::vec3> target);

  struct Run {
    int iterations = 0;
    double relative_residual = 0.0;  // the worst channel's, as the iteration tracked it
  };
  // Iterates from x until every channel's normal-equations residual ‖Mᵀ(rhs − Mx) + d·(t − x)‖
  // is at most that channel's tolerance times ‖Mᵀrhs + d·t‖, or for max_iterations; x receives
  // the result.
  Run solve(std::vector<glm::vec3>& x, int max_iterations, const glm::dvec3& tolerance);

  // That relative residual at x, recomputed from x rather than tracked.
  double relative_residual(std::span<const glm::vec3> x);

  CgForm form() const { return form_; }

 private:
  void upload_x(std::span<const glm::vec3> x);
  // z = the normal-equations residual at x; p = z; partial_a = z·z.
  void record_start(const vk::raii::CommandBuffer& cmd) const;
  glm::dvec3 read_sum(const gpu::Buffer& partials, uint32_t count) const;

  gpu::Context& context_;
  CgForm form_;
  SolveKernels kernels_;
  uint32_t texels_ = 0;
  uint32_t rows_ = 0;                          // rows of M (LeastSquares) or texels (NormalMatrix)
  std::vector<glm::dvec3> mt_rhs_;             // Mᵀ·rhs on the CPU, for the reference norms
  std::optional<DeviceSparseMatrix> forward_;  // M or MᵀM
  std::optional<DeviceSparseMatrix> adjoint_;  // Mᵀ (LeastSquares only)
  gpu::Buffer rhs_;                            // rhs (LeastSquares) or Mᵀ·rhs (NormalMatrix)
  gpu::Buffer x_, p_, z_, q_, r_;              // r_: the data residual rhs − Mx (LeastSquares only)
  gpu::Buffer penalty_weight_, penalty_target_;
  std::vector<glm::vec3> penalty_weight_host_, penalty_target_host_;
  bool has_penalty_ = false;
  gpu::Buffer partial_a_, partial_b_;
};

}  // namespace rayfold
