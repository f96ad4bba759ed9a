#pragma once
// A general sparse matrix in compressed rows with float entries: the form in which the texture
// solver holds its regularized system, that system's transpose and its normal matrix on the CPU.

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

namespace rayfold {

class ThreadPool;

struct SparseMatrix {
  uint32_t rows = 0;
  uint32_t columns = 0;
  std::vector<uint32_t> row_start{0};  // entries of row r are [row_start[r], row_start[r+1])
  std::vector<uint32_t> column;
  std::vector<float> value;

  size_t nonzeros() const { return value.size(); }
  uint32_t row_length(uint32_t row) const { return row_start[row + 1] - row_start[row]; }
  // Closes the row whose entries were pushed onto column/value since the last call.
  void end_row();
};

// Mᵀ, its rows (M's columns) listing M's rows in ascending order.
SparseMatrix transpose(const SparseMatrix& m);
// The same Mᵀ with the pool's threads each filling the rows of one range of M's columns.
SparseMatrix transpose(const SparseMatrix& m, ThreadPool& pool);

// MᵀM from M and Mᵀ, summed in double in ascending row order so the result does not depend on
// the thread count; columns ascending in every row.
SparseMatrix normal_matrix(const SparseMatrix& m, const SparseMatrix& m_transpose, ThreadPool& pool);

// M·x per colour channel, summed in double; the same sums with rows in parallel.
std::vector<glm::dvec3> multiply(const SparseMatrix& m, std::span<const glm::vec3> x);
std::vector<glm::dvec3> multiply(const SparseMatrix& m, std::span<const glm::vec3> x, ThreadPool& pool);

}  // namespace rayfold
