#pragma once
// The conjugate-gradient iteration of CglsSolver (same forms, same per-channel step lengths, same
// stopping rule) run by the host's cores on the compressed rows themselves. solve_system picks it
// when the Vulkan device is itself a CPU (lavapipe): there the JIT-compiled sparse products run
// tens of times slower than native code on the same cores (docs/benchmarks.md, "texture
// inference"), while on a GPU the device kernels are the fast path.
//
// Deterministic whatever the thread count: each product row sums its entries in order, and every
// dot product adds fixed-size blocks' partial sums (in double) in block order.

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/infer/cgls_solver.h"
#include "engine/infer/sparse_matrix.h"

namespace rayfold {

class ThreadPool;

class HostCglsSolver {
 public:
  // Takes M (the solver keeps it, or MᵀM built from it); the pool must outlive the solver.
  HostCglsSolver(SparseMatrix m, std::span<const glm::vec3> rhs, CgForm form, ThreadPool& pool);

  void set_penalty(std::span<const glm::vec3> weight, std::span<const glm::vec3> target);

  using Run = CglsSolver::Run;
  Run solve(std::vector<glm::vec3>& x, int max_iterations, const glm::dvec3& tolerance);
  double relative_residual(std::span<const glm::vec3> x);

  CgForm form() const { return form_; }

  // One texel's (or row's) RGB in the lanes of a 16-byte vector, the fourth lane 0: a product's
  // entry is one gather, one multiply and one add instead of three of each, in the same float
  // operations per channel as glm::vec3, so the results do not change.
  typedef float Rgb4 __attribute__((vector_size(16)));
  using Vector = std::vector<Rgb4>;

  // y = matrix·v, rows on the solver's pool: the product every step runs (rayfold-bench-solve
  // times it against a host copy).
  void multiply(const SparseMatrix& matrix, const Vector& v, Vector& y) const;

 private:
  // z = the normal-equations residual at x_; returns z·z per channel.
  glm::dvec3 start();
  // Σ a[i]·b[i] (weighted by w[i] when given) per channel.
  glm::dvec3 dot(const Vector& a, const Vector& b, const Vector* w = nullptr) const;
  // body(begin, end) over fixed blocks of [0, n), in parallel.
  template <class Body>
  void for_blocks(size_t n, Body&& body) const;
  static Rgb4 rgb4(const glm::vec3& v) { return Rgb4{v.x, v.y, v.z, 0.0f}; }
  static Vector to_rgb4(std::span<const glm::vec3> v);

  CgForm form_;
  ThreadPool& pool_;
  uint32_t texels_ = 0;
  SparseMatrix forward_;  // M or MᵀM
  SparseMatrix adjoint_;  // Mᵀ (LeastSquares only)
  std::vector<glm::dvec3> mt_rhs_;
  glm::dvec3 reference_;  // ‖Mᵀrhs + d·t‖ per channel, the residual's yardstick
  Vector rhs_;                                                // rhs (LeastSquares) or Mᵀ·rhs (NormalMatrix)
  Vector x_, p_, z_, q_, r_;
  Vector penalty_weight_, penalty_target_;
  bool has_penalty_ = false;
};

}  // namespace rayfold
