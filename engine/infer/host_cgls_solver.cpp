#include "engine/infer/host_cgls_solver.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <glm/glm.hpp>

#include "engine/core/error.h"
#include "engine/core/thread_pool.h"

namespace rayfold {
namespace {

// Elements per block of a parallel loop and of a dot product's partial sums: fixed, so the sums
// do not depend on the thread count.
constexpr size_t kBlock = 4096;

}  // namespace

HostCglsSolver::Vector HostCglsSolver::to_rgb4(std::span<const glm::vec3> v) {
  Vector out(v.size());
  for (size_t i = 0; i < v.size(); ++i) out[i] = rgb4(v[i]);
  return out;
}

HostCglsSolver::HostCglsSolver(SparseMatrix m, std::span<const glm::vec3> rhs, CgForm form, ThreadPool& pool)
    : form_(form), pool_(pool), texels_(m.columns) {
  if (rhs.size() != m.rows) throw internal_error("{} right-hand sides for {} rows", rhs.size(), m.rows);
  SparseMatrix mt = transpose(m, pool);
  mt_rhs_ = rayfold::multiply(mt, rhs, pool);
  reference_ = reference_norms(mt_rhs_, {}, {});
  if (form == CgForm::LeastSquares) {
    r_.resize(m.rows);
    q_.resize(m.rows);
    forward_ = std::move(m);
    adjoint_ = std::move(mt);
    rhs_ = to_rgb4(rhs);
  } else {
    forward_ = normal_matrix(m, mt, pool);
    rhs_.resize(texels_);
    for (uint32_t i = 0; i < texels_; ++i) rhs_[i] = rgb4(glm::vec3(mt_rhs_[i]));
    q_.resize(texels_);
  }
  x_.resize(texels_);
  p_.resize(texels_);
  z_.resize(texels_);
}

void HostCglsSolver::set_penalty(std::span<const glm::vec3> weight, std::span<const glm::vec3> target) {
  has_penalty_ = !weight.empty();
  if (has_penalty_ && (weight.size() != texels_ || target.size() != texels_))
    throw internal_error("a penalty of {} weights for {} texels", weight.size(), texels_);
  reference_ = reference_norms(mt_rhs_, weight, target);
  penalty_weight_ = to_rgb4(weight);
  penalty_target_ = to_rgb4(target);
}

template <class Body>
void HostCglsSolver::for_blocks(size_t n, Body&& body) const {
  const size_t blocks = (n + kBlock - 1) / kBlock;
  pool_.parallel_for(
      0, blocks, [&](size_t b) { body(b * kBlock, std::min(n, (b + 1) * kBlock)); },
      std::max<size_t>(1, blocks / (4 * pool_.size())));
}

void HostCglsSolver::multiply(const SparseMatrix& matrix, const Vector& v, Vector& y) const {
  for_blocks(matrix.rows, [&](size_t begin, size_t end) {
    const uint32_t* column = matrix.column.data();
    const float* value = matrix.value.data();
    const uint32_t* row_start = matrix.row_start.data();
    const Rgb4* in = v.data();
    // Four rows at a time, each summing its own entries in order: one row's sum is a chain of
    // dependent adds (4 cycles each) that left the cores idle between gathers; four chains in
    // flight overlap them, and every row's sum is still the same sequence of float operations.
    size_t r = begin;
    for (; r + 4 <= end; r += 4) {
      uint32_t e0 = row_start[r], e1 = row_start[r + 1], e2 = row_start[r + 2], e3 = row_start[r + 3];
      const uint32_t n = std::min({e1 - e0, e2 - e1, e3 - e2, row_start[r + 4] - e3});
      Rgb4 s0 = {0.0f, 0.0f, 0.0f, 0.0f}, s1 = s0, s2 = s0, s3 = s0;
      for (uint32_t k = 0; k < n; ++k, ++e0, ++e1, ++e2, ++e3) {
        s0 += value[e0] * in[column[e0]];
        s1 += value[e1] * in[column[e1]];
        s2 += value[e2] * in[column[e2]];
        s3 += value[e3] * in[column[e3]];
      }
      for (; e0 < row_start[r + 1]; ++e0) s0 += value[e0] * in[column[e0]];
      for (; e1 < row_start[r + 2]; ++e1) s1 += value[e1] * in[column[e1]];
      for (; e2 < row_start[r + 3]; ++e2) s2 += value[e2] * in[column[e2]];
      for (; e3 < row_start[r + 4]; ++e3) s3 += value[e3] * in[column[e3]];
      y[r] = s0, y[r + 1] = s1, y[r + 2] = s2, y[r + 3] = s3;
    }
    for (; r < end; ++r) {
      Rgb4 sum = {0.0f, 0.0f, 0.0f, 0.0f};
      for (uint32_t e = row_start[r]; e < row_start[r + 1]; ++e) sum += value[e] * in[column[e]];
      y[r] = sum;
    }
  });
}

glm::dvec3 HostCglsSolver::dot(const Vector& a, const Vector& b, const Vector* w) const {
  std::vector<glm::dvec3> partial((a.size() + kBlock - 1) / kBlock, glm::dvec3(0.0));
  for_blocks(a.size(), [&](size_t begin, size_t end) {
    glm::dvec3 sum(0.0);
    auto add = [&sum](const Rgb4& product) { sum += glm::dvec3(product[0], product[1], product[2]); };
    if (w)
      for (size_t i = begin; i < end; ++i) add((*w)[i] * a[i] * b[i]);
    else
      for (size_t i = begin; i < end; ++i) add(a[i] * b[i]);
    partial[begin / kBlock] = sum;
  });
  glm::dvec3 total(0.0);
  for (const glm::dvec3& s : partial) total += s;
  return total;
}

glm::dvec3 HostCglsSolver::start() {
  if (form_ == CgForm::LeastSquares) {
    multiply(forward_, x_, r_);
    for_blocks(r_.size(), [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) r_[i] = rhs_[i] - r_[i];
    });
    multiply(adjoint_, r_, z_);
  } else {
    multiply(forward_, x_, z_);
    for_blocks(z_.size(), [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) z_[i] = rhs_[i] - z_[i];
    });
  }
  if (has_penalty_)
    for_blocks(texels_, [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) z_[i] += penalty_weight_[i] * (penalty_target_[i] - x_[i]);
    });
  p_ = z_;
  return dot(z_, z_);
}

HostCglsSolver::Run HostCglsSolver::solve(std::vector<glm::vec3>& x, int max_iterations, const glm::dvec3& tolerance) {
  if (x.size() != texels_) throw internal_error("a start vector of {} values for {} texels", x.size(), texels_);
  x_ = to_rgb4(x);
  CgChannels channels(reference_, start(), tolerance);
  glm::dvec3 beta(0.0);
  auto lanes = [](const glm::dvec3& s) { return rgb4(glm::vec3(s)); };

  Run run;
  for (; run.iterations < max_iterations && channels.any_active(); ++run.iterations) {
    // q = (M or MᵀM + D)·p after p = z + β·p; δ = the step's curvature p·(MᵀM + D)·p.
    if (run.iterations > 0) {
      const Rgb4 b = lanes(beta);
      for_blocks(texels_, [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i) p_[i] = z_[i] + b * p_[i];
      });
    }
    multiply(forward_, p_, q_);
    glm::dvec3 delta;
    if (form_ == CgForm::LeastSquares) {
      delta = dot(q_, q_);
      if (has_penalty_) delta += dot(p_, p_, &penalty_weight_);
    } else {
      if (has_penalty_)
        for_blocks(texels_, [&](size_t begin, size_t end) {
          for (size_t i = begin; i < end; ++i) q_[i] += penalty_weight_[i] * p_[i];
        });
      delta = dot(p_, q_);
    }
    const Rgb4 a = lanes(channels.step(delta));

    // x += α·p, then z = the new normal residual and γ = z·z.
    for_blocks(texels_, [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) x_[i] += a * p_[i];
    });
    if (form_ == CgForm::LeastSquares) {
      for_blocks(r_.size(), [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i) r_[i] -= a * q_[i];
      });
      multiply(adjoint_, r_, z_);
      if (has_penalty_)
        for_blocks(texels_, [&](size_t begin, size_t end) {
          for (size_t i = begin; i < end; ++i) z_[i] += penalty_weight_[i] * (penalty_target_[i] - x_[i]);
        });
    } else {
      for_blocks(texels_, [&](size_t begin, size_t end) {
        for (size_t i = begin; i < end; ++i) z_[i] -= a * q_[i];
      });
    }
    beta = channels.next(dot(z_, z_));
  }
  run.relative_residual = channels.relative_residual();
  for (size_t i = 0; i < texels_; ++i) x[i] = glm::vec3(x_[i][0], x_[i][1], x_[i][2]);
  return run;
}

double HostCglsSolver::relative_residual(std::span<const glm::vec3> x) {
  if (x.size() != texels_) throw internal_error("a start vector of {} values for {} texels", x.size(), texels_);
  x_ = to_rgb4(x);
  const glm::dvec3 gamma = start();
  return worst_relative_residual(gamma, reference_);
}

}  // namespace rayfold
