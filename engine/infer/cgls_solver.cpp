#include "engine/infer/cgls_solver.h"

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

#include "engine/core/error.h"

namespace rayfold {
namespace {

gpu::Buffer make_partials(gpu::Context& context, uint32_t count) {
  return gpu::Buffer(context, std::max<uint64_t>(SolveKernels::dot_partial_count(count), 1) * sizeof(glm::vec4),
                     vk::BufferUsageFlagBits::eStorageBuffer, gpu::MemoryUse::Readback);
}

std::vector<glm::vec4> padded(std::span<const glm::vec3> v) {
  std::vector<glm::vec4> out(v.size());
  for (size_t i = 0; i < v.size(); ++i) out[i] = glm::vec4(v[i], 0.0f);
  return out;
}

std::vector<glm::vec4> padded(std::span<const glm::dvec3> v) {
  std::vector<glm::vec4> out(v.size());
  for (size_t i = 0; i < v.size(); ++i) out[i] = glm::vec4(glm::vec3(v[i]), 0.0f);
  return out;
}

glm::vec4 per_channel(const glm::dvec3& v) { return glm::vec4(glm::vec3(v), 0.0f); }

}  // namespace

CglsSolver::CglsSolver(gpu::Context& context, const SparseMatrix& m, std::span<const glm::vec3> rhs, CgForm form,
                       uint64_t max_binding_bytes, ThreadPool& pool)
    : context_(context), form_(form), kernels_(context), texels_(m.columns) {
  if (rhs.size() != m.rows) throw internal_error("{} right-hand sides for {} rows", rhs.size(), m.rows);
  const SparseMatrix mt = transpose(m, pool);
  mt_rhs_ = multiply(mt, rhs, pool);
  if (form == CgForm::LeastSquares) {
    rows_ = m.rows;
    forward_.emplace(context, m, max_binding_bytes);
    adjoint_.emplace(context, mt, max_binding_bytes);
    rhs_ = make_device_vector(context, rows_);
    rhs_.upload(context, std::span<const glm::vec4>(padded(rhs)));
    r_ = make_device_vector(context, rows_);
  } else {
    rows_ = texels_;
    forward_.emplace(context, normal_matrix(m, mt, pool), max_binding_bytes);
    rhs_ = make_device_vector(context, texels_);
    rhs_.upload(context, std::span<const glm::vec4>(padded(std::span<const glm::dvec3>(mt_rhs_))));
  }
  x_ = make_device_vector(context, texels_);
  p_ = make_device_vector(context, texels_);
  z_ = make_device_vector(context, texels_);
  q_ = make_device_vector(context, rows_);
  partial_a_ = make_partials(context, std::max(texels_, rows_));
  partial_b_ = make_partials(context, texels_);
}

void CglsSolver::set_penalty(std::span<const glm::vec3> weight, std::span<const glm::vec3> target) {
  has_penalty_ = !weight.empty();
  penalty_weight_host_.assign(weight.begin(), weight.end());
  penalty_target_host_.assign(target.begin(), target.end());
  if (!has_penalty_) return;
  if (weight.size() != texels_ || target.size() != texels_)
    throw internal_error("a penalty of {} weights for {} texels", weight.size(), texels_);
  if (penalty_weight_.size() == 0) {
    penalty_weight_ = make_device_vector(context_, texels_);
    penalty_target_ = make_device_vector(context_, texels_);
  }
  penalty_weight_.upload(context_, std::span<const glm::vec4>(padded(weight)));
  penalty_target_.upload(context_, std::span<const glm::vec4>(padded(target)));
}

void CglsSolver::upload_x(std::span<const glm::vec3> x) {
  if (x.size() != texels_) throw internal_error("a start vector of {} values for {} texels", x.size(), texels_);
  x_.upload(context_, std::span<const glm::vec4>(padded(x)));
}

void CglsSolver::record_start(const vk::raii::CommandBuffer& cmd) const {
  barrier_between_passes(cmd);
  const glm::vec4 one(1.0f), minus_one(-1.0f);
  if (form_ == CgForm::LeastSquares) {
    kernels_.multiply(cmd, *forward_, x_, r_);
    barrier_between_passes(cmd);
    kernels_.combine(cmd, one, rhs_, minus_one, r_, rows_);
    barrier_between_passes(cmd);
    kernels_.multiply(cmd, *adjoint_, r_, z_);
  } else {
    kernels_.multiply(cmd, *forward_, x_, z_);
    barrier_between_passes(cmd);
    kernels_.combine(cmd, one, rhs_, minus_one, z_, texels_);
  }
  if (has_penalty_) {
    barrier_between_passes(cmd);
    kernels_.add_diagonal(cmd, penalty_weight_, 1.0f, penalty_target_, -1.0f, x_, z_, texels_);
  }
  barrier_between_passes(cmd);
  cmd.copyBuffer(z_.handle(), p_.handle(), vk::BufferCopy{.size = uint64_t{texels_} * sizeof(glm::vec4)});
  kernels_.dot_partials(cmd, z_, z_, nullptr, partial_a_, texels_);
  gpu::barrier_to_host(cmd);
}

glm::dvec3 CglsSolver::read_sum(const gpu::Buffer& partials, uint32_t count) const {
  const auto values = partials.download<glm::vec4>(context_, SolveKernels::dot_partial_count(count));
  glm::dvec3 sum(0.0);
  for (const glm::vec4& v : values) sum += glm::dvec3(glm::vec3(v));
  return sum;
}

double worst_relative_residual(const glm::dvec3& residual_squared, const glm::dvec3& reference) {
  const double largest = std::max({reference.x, reference.y, reference.z});
  double worst = 0.0;
  for (int c = 0; c < 3; ++c) {
    const double scale = reference[c] > 0.0 ? reference[c] : (largest > 0.0 ? largest : 1.0);
    worst = std::max(worst, std::sqrt(std::max(residual_squared[c], 0.0)) / scale);
  }
  return worst;
}

glm::dvec3 reference_norms(std::span<const glm::dvec3> mt_rhs, std::span<const glm::vec3> weight,
                           std::span<const glm::vec3> target) {
  glm::dvec3 sum(0.0);
  for (size_t i = 0; i < mt_rhs.size(); ++i) {
    glm::dvec3 c = mt_rhs[i];
    if (!weight.empty()) c += glm::dvec3(weight[i]) * glm::dvec3(target[i]);
    sum += c * c;
  }
  return glm::sqrt(sum);
}

CgChannels::CgChannels(const glm::dvec3& reference, const glm::dvec3& gamma, const glm::dvec3& tolerance)
    : reference_(reference), gamma_(gamma), tolerance_(tolerance) {
  for (int c = 0; c < 3; ++c) active_[c] = above_tolerance(c);
}

bool CgChannels::above_tolerance(int channel) const {
  glm::dvec3 g(0.0);
  g[channel] = gamma_[channel];
  return worst_relative_residual(g, reference_) > tolerance_[channel];
}

glm::dvec3 CgChannels::step(const glm::dvec3& delta) {
  glm::dvec3 alpha(0.0);
  for (int c = 0; c < 3; ++c) {
    if (active_[c] && delta[c] > 0.0 && std::isfinite(delta[c])) alpha[c] = gamma_[c] / delta[c];
    else active_[c] = false;
  }
  return alpha;
}

glm::dvec3 CgChannels::next(const glm::dvec3& gamma_next) {
  if (!std::isfinite(gamma_next.x + gamma_next.y + gamma_next.z)) throw internal_error("the texture solve diverged");
  glm::dvec3 beta(0.0);
  for (int c = 0; c < 3; ++c) {
    beta[c] = active_[c] && gamma_[c] > 0.0 ? gamma_next[c] / gamma_[c] : 0.0;
    if (active_[c]) gamma_[c] = gamma_next[c];
    active_[c] = active_[c] && above_tolerance(c);
  }
  return beta;
}

CglsSolver::Run CglsSolver::solve(std::vector<glm::vec3>& x, int max_iterations, const glm::dvec3& tolerance) {
  upload_x(x);
  context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) { record_start(cmd); });
  CgChannels channels(reference_norms(mt_rhs_, penalty_weight_host_, penalty_target_host_),
                      read_sum(partial_a_, texels_), tolerance);
  glm::dvec3 beta(0.0);

  Run run;
  const glm::vec4 one(1.0f);
  for (; run.iterations < max_iterations && channels.any_active(); ++run.iterations) {
    // q = (M or MᵀM + D)·p after p = z + β·p; δ = the step's curvature p·(MᵀM + D)·p.
    context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
      barrier_between_passes(cmd);
      if (run.iterations > 0) {
        kernels_.combine(cmd, one, z_, per_channel(beta), p_, texels_);
        barrier_between_passes(cmd);
      }
      kernels_.multiply(cmd, *forward_, p_, q_);
      barrier_between_passes(cmd);
      if (form_ == CgForm::LeastSquares) {
        kernels_.dot_partials(cmd, q_, q_, nullptr, partial_a_, rows_);
        if (has_penalty_) kernels_.dot_partials(cmd, p_, p_, &penalty_weight_, partial_b_, texels_);
      } else {
        if (has_penalty_) {
          kernels_.add_diagonal(cmd, penalty_weight_, 0.0f, penalty_target_, 1.0f, p_, q_, texels_);
          barrier_between_passes(cmd);
        }
        kernels_.dot_partials(cmd, p_, q_, nullptr, partial_a_, texels_);
      }
      gpu::barrier_to_host(cmd);
    });
    glm::dvec3 delta = read_sum(partial_a_, rows_);
    if (form_ == CgForm::LeastSquares && has_penalty_) delta += read_sum(partial_b_, texels_);
    const glm::dvec3 alpha = channels.step(delta);

    // x += α·p, then z = the new normal residual and γ = z·z.
    context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
      barrier_between_passes(cmd);
      kernels_.combine(cmd, per_channel(alpha), p_, one, x_, texels_);
      if (form_ == CgForm::LeastSquares) {
        kernels_.combine(cmd, per_channel(-alpha), q_, one, r_, rows_);
        barrier_between_passes(cmd);
        kernels_.multiply(cmd, *adjoint_, r_, z_);
        if (has_penalty_) {
          barrier_between_passes(cmd);
          kernels_.add_diagonal(cmd, penalty_weight_, 1.0f, penalty_target_, -1.0f, x_, z_, texels_);
        }
      } else {
        kernels_.combine(cmd, per_channel(-alpha), q_, one, z_, texels_);
      }
      barrier_between_passes(cmd);
      kernels_.dot_partials(cmd, z_, z_, nullptr, partial_a_, texels_);
      gpu::barrier_to_host(cmd);
    });
    beta = channels.next(read_sum(partial_a_, texels_));
  }
  run.relative_residual = channels.relative_residual();

  const auto values = x_.download<glm::vec4>(context_, texels_);
  for (uint32_t i = 0; i < texels_; ++i) x[i] = glm::vec3(values[i]);
  return run;
}

double CglsSolver::relative_residual(std::span<const glm::vec3> x) {
  upload_x(x);
  context_.submit_and_wait([&](const vk::raii::CommandBuffer& cmd) { record_start(cmd); });
  return worst_relative_residual(read_sum(partial_a_, texels_),
                                 reference_norms(mt_rhs_, penalty_weight_host_, penalty_target_host_));
}

}  // namespace rayfold
