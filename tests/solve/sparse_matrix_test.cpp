// The solver's sparse-matrix pieces: the transpose and the CPU-built normal matrix against Eigen,
// the parallel CPU product against the serial one, and the device's sliced-ELL product, chunked
// and not, against the CPU product.

#include <algorithm>
#include <cstring>
#include <iostream>

#include <gtest/gtest.h>
#include <Eigen/Sparse>

#include "engine/core/thread_pool.h"
#include "engine/infer/device_sparse_matrix.h"
#include "engine/infer/regularized_system.h"
#include "engine/infer/solve_kernels.h"
#include "tests/support/synthetic_matrix.h"
#include "tests/support/vulkan_fixture.h"

namespace rayfold {
namespace {

using test::VulkanTest;

SparseMatrix trilinear_system() {
  const RenderingMatrix a = test::random_samples(16, 1200, 0.0f, 3.5f, 5);
  const std::vector<glm::vec3> b(a.rows());
  return build_regularized_system(std::array{Observation{&a, b}}, 0.01f).matrix;
}

Eigen::SparseMatrix<double> to_eigen(const SparseMatrix& m) {
  std::vector<Eigen::Triplet<double>> triplets;
  for (uint32_t r = 0; r < m.rows; ++r)
    for (uint32_t e = m.row_start[r]; e < m.row_start[r + 1]; ++e) triplets.emplace_back(r, m.column[e], m.value[e]);
  Eigen::SparseMatrix<double> out(m.rows, m.columns);
  out.setFromTriplets(triplets.begin(), triplets.end());
  return out;
}

TEST(SparseMatrix, NormalMatrixEqualsEigenProduct) {
  const SparseMatrix m = trilinear_system();
  ThreadPool pool(3);
  const SparseMatrix n = normal_matrix(m, transpose(m), pool);
  const Eigen::MatrixXd expected = Eigen::MatrixXd(to_eigen(m).transpose() * to_eigen(m));
  const Eigen::MatrixXd actual = Eigen::MatrixXd(to_eigen(n));
  EXPECT_LE((actual - expected).cwiseAbs().maxCoeff(), 1e-6 * expected.cwiseAbs().maxCoeff());
  EXPECT_LE((actual - actual.transpose()).cwiseAbs().maxCoeff(), 0.0);
  for (uint32_t r = 0; r < n.rows; ++r)
    for (uint32_t e = n.row_start[r] + 1; e < n.row_start[r + 1]; ++e) EXPECT_LT(n.column[e - 1], n.column[e]);
}

// Mᵀ against Eigen, its rows listing M's rows in ascending order, and the parallel transpose and
// product M·x bit for bit the serial ones.
TEST(SparseMatrix, TransposeAndParallelProduct) {
  // 64k rows: four of the parallel product's blocks.
  const RenderingMatrix a = test::random_samples(64, 64 * 1024, 0.0f, 3.5f, 11);
  const std::vector<glm::vec3> b(a.rows());
  const SparseMatrix m = build_regularized_system(std::array{Observation{&a, b}}, 0.01f).matrix;
  const SparseMatrix t = transpose(m);
  ASSERT_EQ(t.rows, m.columns);
  ASSERT_EQ(t.columns, m.rows);
  const Eigen::SparseMatrix<double> expected = to_eigen(m).transpose();
  EXPECT_EQ((to_eigen(t) - expected).norm(), 0.0);
  for (uint32_t r = 0; r < t.rows; ++r)
    for (uint32_t e = t.row_start[r] + 1; e < t.row_start[r + 1]; ++e) ASSERT_LT(t.column[e - 1], t.column[e]);
  const std::vector<glm::vec3> x = test::random_texture(m.columns, -1.0f, 1.0f, 3);
  ThreadPool three(3);
  const SparseMatrix parallel = transpose(m, three);
  EXPECT_EQ(parallel.row_start, t.row_start);
  EXPECT_EQ(parallel.column, t.column);
  EXPECT_EQ(parallel.value, t.value);
  EXPECT_EQ(multiply(m, x, three), multiply(m, x));
}

class DeviceProduct : public VulkanTest {
 protected:
  // y = M·x on the device with chunks of at most chunk_bytes.
  std::vector<glm::vec4> product(const SparseMatrix& m, std::span<const glm::vec4> x, uint64_t chunk_bytes,
                                 size_t* chunks) {
    const DeviceSparseMatrix device(context(), m, chunk_bytes);
    *chunks = device.chunks().size();
    const SolveKernels kernels(context());
    gpu::Buffer xs = make_device_vector(context(), m.columns), ys = make_device_vector(context(), m.rows);
    xs.upload(context(), x);
    context().submit_and_wait([&](const vk::raii::CommandBuffer& cmd) { kernels.multiply(cmd, device, xs, ys); });
    return ys.download<glm::vec4>(context(), m.rows);
  }
};

TEST_F(DeviceProduct, ChunkedSlicedEllEqualsCpuProduct) {
  const SparseMatrix m = trilinear_system();
  // Aᵀ has rows from empty to dozens of entries: the case slices with their own widths serve.
  for (const SparseMatrix& matrix : {m, transpose(m)}) {
    std::vector<glm::vec3> x3 = test::random_texture(matrix.columns, -1.0f, 1.0f, 9);
    std::vector<glm::vec4> x(x3.size());
    for (size_t i = 0; i < x.size(); ++i) x[i] = glm::vec4(x3[i], 0.0f);
    const std::vector<glm::dvec3> expected = multiply(matrix, x3);
    size_t whole_chunks = 0, small_chunks = 0;
    const auto whole = product(matrix, x, 128ull << 20, &whole_chunks);
    // Chunks no larger than the widest slice.
    uint32_t widest = 0;
    for (uint32_t r = 0; r < matrix.rows; ++r) widest = std::max(widest, matrix.row_length(r));
    const uint64_t chunk_bytes = uint64_t{DeviceSparseMatrix::kSliceHeight} * widest * sizeof(float);
    const auto chunked = product(matrix, x, chunk_bytes, &small_chunks);
    EXPECT_EQ(whole_chunks, 1u);
    EXPECT_GE(small_chunks, 2u);
    std::cout << "[ solve    ] " << matrix.rows << "×" << matrix.columns << ": " << small_chunks << " chunks of ≤ "
              << chunk_bytes << " bytes\n";
    double worst = 0.0;
    for (uint32_t r = 0; r < matrix.rows; ++r)
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(whole[r][c] - expected[r][c]));
    EXPECT_LE(worst, 1e-5);
    EXPECT_EQ(std::memcmp(whole.data(), chunked.data(), whole.size() * sizeof(glm::vec4)), 0);
  }
}

}  // namespace
}  // namespace rayfold
