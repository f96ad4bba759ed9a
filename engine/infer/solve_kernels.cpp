#include "engine/infer/solve_kernels.h"

#include <algorithm>
#include <cstddef>

#include "engine/core/error.h"
#include "shaders/constants.h"  // generated from shaders/include/*.glsl

namespace rayfold {
namespace {

constexpr auto kStorage = vk::DescriptorType::eStorageBuffer;
// Vulkan guarantees 65535 workgroups per dimension; longer dispatches are split.
constexpr uint32_t kMaxGroups = 65535;

namespace shader = glsl::solve;

// The kernels' push constants, mirroring the structs of shaders/include/solve.glsl; the asserts
// state the offsets GLSL gives them (std430), and each size is where the last member ends.
struct MultiplyParams {
  uint32_t first_row;
  uint32_t row_count;
  uint32_t group_offset;
};
static_assert(sizeof(MultiplyParams) == 12);
static_assert(offsetof(MultiplyParams, first_row) == 0);
static_assert(offsetof(MultiplyParams, row_count) == 4);
static_assert(offsetof(MultiplyParams, group_offset) == 8);

struct CombineParams {
  glm::vec4 a;
  glm::vec4 b;
  uint32_t count;
  uint32_t group_offset;
};
static_assert(sizeof(CombineParams) == 40);
static_assert(offsetof(CombineParams, a) == 0);
static_assert(offsetof(CombineParams, b) == 16);
static_assert(offsetof(CombineParams, count) == 32);
static_assert(offsetof(CombineParams, group_offset) == 36);

struct DiagonalParams {
  float a;
  float b;
  uint32_t count;
  uint32_t group_offset;
};
static_assert(sizeof(DiagonalParams) == 16);
static_assert(offsetof(DiagonalParams, a) == 0);
static_assert(offsetof(DiagonalParams, b) == 4);
static_assert(offsetof(DiagonalParams, count) == 8);
static_assert(offsetof(DiagonalParams, group_offset) == 12);

struct DotParams {
  uint32_t count;
  uint32_t group_offset;
  uint32_t weighted;
};
static_assert(sizeof(DotParams) == 12);
static_assert(offsetof(DotParams, count) == 0);
static_assert(offsetof(DotParams, group_offset) == 4);
static_assert(offsetof(DotParams, weighted) == 8);

static_assert(DeviceSparseMatrix::kSliceHeight == shader::kSliceHeight);
static_assert(SolveKernels::kDotBlock == shader::kVectorGroupSize * shader::kDotPerInvocation);

// Calls dispatch(first_group, groups) for pieces of at most kMaxGroups workgroups.
template <typename Dispatch>
void split_dispatch(uint32_t total_groups, Dispatch&& dispatch) {
  for (uint32_t first = 0; first < total_groups; first += kMaxGroups)
    dispatch(first, std::min(kMaxGroups, total_groups - first));
}

uint32_t groups_for(uint32_t count, uint32_t group_size) { return (count + group_size - 1) / group_size; }

}  // namespace

SolveKernels::SolveKernels(const gpu::Context& context)
    : multiply_(context, "solve_multiply.comp", {kStorage, kStorage, kStorage, kStorage, kStorage},
                sizeof(MultiplyParams)),
      combine_(context, "solve_combine.comp", {kStorage, kStorage}, sizeof(CombineParams)),
      diagonal_(context, "solve_diagonal.comp", {kStorage, kStorage, kStorage, kStorage}, sizeof(DiagonalParams)),
      dot_(context, "solve_dot.comp", {kStorage, kStorage, kStorage, kStorage}, sizeof(DotParams)) {}

void SolveKernels::multiply(const vk::raii::CommandBuffer& cmd, const DeviceSparseMatrix& m, const gpu::Buffer& x,
                            const gpu::Buffer& y) const {
  if (x.size() < uint64_t{m.columns()} * sizeof(glm::vec4) || y.size() < uint64_t{m.rows()} * sizeof(glm::vec4))
    throw internal_error("M·x with vectors smaller than the {}×{} matrix", m.rows(), m.columns());
  // Chunks write disjoint rows of y and only read x, so they need no barriers between them.
  for (const DeviceSparseMatrix::Chunk& chunk : m.chunks()) {
    multiply_.bind(cmd, gpu::DescriptorWrites()
                            .storage_buffer(0, chunk.slices)
                            .storage_buffer(1, chunk.columns)
                            .storage_buffer(2, chunk.weights)
                            .storage_buffer(3, x)
                            .storage_buffer(4, y));
    split_dispatch(groups_for(chunk.row_count, shader::kMultiplyGroupSize), [&](uint32_t first, uint32_t groups) {
      multiply_.push_constants(cmd, MultiplyParams{chunk.first_row, chunk.row_count, first});
      cmd.dispatch(groups, 1, 1);
    });
  }
}

void SolveKernels::combine(const vk::raii::CommandBuffer& cmd, glm::vec4 a, const gpu::Buffer& x, glm::vec4 b,
                           const gpu::Buffer& y, uint32_t count) const {
  combine_.bind(cmd, gpu::DescriptorWrites().storage_buffer(0, x).storage_buffer(1, y));
  split_dispatch(groups_for(count, shader::kVectorGroupSize), [&](uint32_t first, uint32_t groups) {
    combine_.push_constants(cmd, CombineParams{a, b, count, first});
    cmd.dispatch(groups, 1, 1);
  });
}

void SolveKernels::add_diagonal(const vk::raii::CommandBuffer& cmd, const gpu::Buffer& d, float a, const gpu::Buffer& t,
                                float b, const gpu::Buffer& w, const gpu::Buffer& y, uint32_t count) const {
  diagonal_.bind(
      cmd, gpu::DescriptorWrites().storage_buffer(0, d).storage_buffer(1, t).storage_buffer(2, w).storage_buffer(3, y));
  split_dispatch(groups_for(count, shader::kVectorGroupSize), [&](uint32_t first, uint32_t groups) {
    diagonal_.push_constants(cmd, DiagonalParams{a, b, count, first});
    cmd.dispatch(groups, 1, 1);
  });
}

void SolveKernels::dot_partials(const vk::raii::CommandBuffer& cmd, const gpu::Buffer& x, const gpu::Buffer& y,
                                const gpu::Buffer* weight, const gpu::Buffer& partials, uint32_t count) const {
  if (partials.size() < uint64_t{dot_partial_count(count)} * sizeof(glm::vec4))
    throw internal_error("{} dot partials do not fit a {}-byte buffer", dot_partial_count(count), partials.size());
  dot_.bind(cmd, gpu::DescriptorWrites()
                     .storage_buffer(0, x)
                     .storage_buffer(1, y)
                     .storage_buffer(2, weight ? *weight : x)
                     .storage_buffer(3, partials));
  split_dispatch(dot_partial_count(count), [&](uint32_t first, uint32_t groups) {
    dot_.push_constants(cmd, DotParams{count, first, weight ? 1u : 0u});
    cmd.dispatch(groups, 1, 1);
  });
}

gpu::Buffer make_device_vector(gpu::Context& context, uint32_t count) {
  gpu::Buffer buffer(context, std::max<uint64_t>(count, 1) * sizeof(glm::vec4), vk::BufferUsageFlagBits::eStorageBuffer,
                     gpu::MemoryUse::DeviceLocal);
  context.submit_and_wait(
      [&](const vk::raii::CommandBuffer& cmd) { cmd.fillBuffer(buffer.handle(), 0, VK_WHOLE_SIZE, 0); });
  return buffer;
}

void barrier_between_passes(const vk::raii::CommandBuffer& cmd) {
  const vk::MemoryBarrier2 barrier{
      .srcStageMask = vk::PipelineStageFlagBits2::eTransfer | vk::PipelineStageFlagBits2::eComputeShader,
      .srcAccessMask = vk::AccessFlagBits2::eTransferWrite | vk::AccessFlagBits2::eShaderWrite,
      .dstStageMask = vk::PipelineStageFlagBits2::eComputeShader | vk::PipelineStageFlagBits2::eTransfer,
      .dstAccessMask = vk::AccessFlagBits2::eShaderRead | vk::AccessFlagBits2::eShaderWrite |
                       vk::AccessFlagBits2::eTransferRead | vk::AccessFlagBits2::eTransferWrite};
  cmd.pipelineBarrier2(vk::DependencyInfo{.memoryBarrierCount = 1, .pMemoryBarriers = &barrier});
}

}  // namespace rayfold
