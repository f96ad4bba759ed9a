#pragma once
// The compute passes of the device texture solver, recorded into the caller's command buffer.
// Vectors are storage buffers of vec4 per element (RGB in xyz, w unused) so that one gather
// fetches a texel's three channels.

#include <cstdint>

#include <glm/vec4.hpp>

#include "engine/gpu/pipeline.h"
#include "engine/infer/device_sparse_matrix.h"

namespace rayfold {

class SolveKernels {
 public:
  explicit SolveKernels(const gpu::Context& context);

  // y = M·x; x has M.columns() elements, y M.rows().
  void multiply(const vk::raii::CommandBuffer& cmd, const DeviceSparseMatrix& m, const gpu::Buffer& x,
                const gpu::Buffer& y) const;
  // y = a·x + b·y per channel.
  void combine(const vk::raii::CommandBuffer& cmd, glm::vec4 a, const gpu::Buffer& x, glm::vec4 b, const gpu::Buffer& y,
               uint32_t count) const;
  // y += d·(a·t + b·w) elementwise.
  void add_diagonal(const vk::raii::CommandBuffer& cmd, const gpu::Buffer& d, float a, const gpu::Buffer& t, float b,
                    const gpu::Buffer& w, const gpu::Buffer& y, uint32_t count) const;
  // partials[g] = Σ x·y (·weight when given) over elements [g·kDotBlock, (g+1)·kDotBlock);
  // partials needs dot_partial_count(count) elements.
  void dot_partials(const vk::raii::CommandBuffer& cmd, const gpu::Buffer& x, const gpu::Buffer& y,
                    const gpu::Buffer* weight, const gpu::Buffer& partials, uint32_t count) const;

  static constexpr uint32_t kDotBlock = 256 * 16;  // solve_dot.comp: workgroup size × loads each
  static uint32_t dot_partial_count(uint32_t count) { return (count + kDotBlock - 1) / kDotBlock; }

 private:
  gpu::ComputePipeline multiply_;
  gpu::ComputePipeline combine_;
  gpu::ComputePipeline diagonal_;
  gpu::ComputePipeline dot_;
};

// A zero-filled device vector of count vec4 elements.
gpu::Buffer make_device_vector(gpu::Context& context, uint32_t count);

// Orders every earlier copy and compute write before later compute and copy accesses.
void barrier_between_passes(const vk::raii::CommandBuffer& cmd);

}  // namespace rayfold
