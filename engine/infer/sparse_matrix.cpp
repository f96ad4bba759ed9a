#include "engine/infer/sparse_matrix.h"

#include <algorithm>

#include <glm/vec3.hpp>

#include "engine/core/error.h"
#include "engine/core/thread_pool.h"

namespace rayfold {

void SparseMatrix::end_row() {
  if (value.size() > UINT32_MAX) throw internal_error("a sparse matrix of more than 2^32 entries");
  row_start.push_back(static_cast<uint32_t>(value.size()));
  ++rows;
}

namespace {

// Mᵀ's shape with its entries unfilled: row_start counts M's entries per column.
SparseMatrix transpose_shape(const SparseMatrix& m) {
  SparseMatrix t;
  t.rows = m.columns;
  t.columns = m.rows;
  t.row_start.assign(size_t{m.columns} + 1, 0);
  for (uint32_t c : m.column) ++t.row_start[c + 1];
  for (uint32_t c = 0; c < m.columns; ++c) t.row_start[c + 1] += t.row_start[c];
  t.column.resize(m.nonzeros());
  t.value.resize(m.nonzeros());
  return t;
}

// Fills Mᵀ's rows [first, last) (M's columns) by one sweep of M's rows in order.
void fill_transpose(const SparseMatrix& m, uint32_t first, uint32_t last, SparseMatrix& t) {
  std::vector<uint32_t> next(t.row_start.begin() + first, t.row_start.begin() + last);
  const uint32_t width = last - first;
  for (uint32_t r = 0; r < m.rows; ++r)
    for (uint32_t e = m.row_start[r]; e < m.row_start[r + 1]; ++e) {
      const uint32_t c = m.column[e] - first;  // wraps above width for columns below first
      if (c >= width) continue;
      const uint32_t slot = next[c]++;
      t.column[slot] = r;
      t.value[slot] = m.value[e];
    }
}

}  // namespace

SparseMatrix transpose(const SparseMatrix& m) {
  SparseMatrix t = transpose_shape(m);
  fill_transpose(m, 0, m.columns, t);
  return t;
}

SparseMatrix transpose(const SparseMatrix& m, ThreadPool& pool) {
  SparseMatrix t = transpose_shape(m);
  // Ranges of M's columns holding equal shares of the entries. Each thread sweeps all of M but
  // writes only its own rows of Mᵀ, so two threads share a cache line only where their ranges
  // meet (a split by M's rows wrote both ends of every column's run from two cores, and was slower).
  const size_t parts = std::max<size_t>(1, pool.size());
  std::vector<uint32_t> bound(parts + 1, m.columns);
  bound[0] = 0;
  for (size_t p = 1; p < parts; ++p) {
    const uint64_t target = uint64_t{m.nonzeros()} * p / parts;
    bound[p] = uint32_t(std::lower_bound(t.row_start.begin(), t.row_start.end() - 1, target) - t.row_start.begin());
    bound[p] = std::max(bound[p], bound[p - 1]);
  }
  pool.parallel_for(0, parts, [&](size_t p) { fill_transpose(m, bound[p], bound[p + 1], t); });
  return t;
}

SparseMatrix normal_matrix(const SparseMatrix& m, const SparseMatrix& m_transpose, ThreadPool& pool) {
  const uint32_t n = m.columns;
  // Rows are built in blocks by the pool, each block with its own dense accumulator, then joined
  // in block order.
  constexpr uint32_t kBlockRows = 4096;
  const uint32_t blocks = (n + kBlockRows - 1) / kBlockRows;
  struct Block {
    std::vector<uint32_t> row_length;
    std::vector<uint32_t> column;
    std::vector<float> value;
  };
  std::vector<Block> built(blocks);
  pool.parallel_for(0, blocks, [&](size_t b) {
    std::vector<double> sum(n, 0.0);
    std::vector<uint8_t> touched(n, 0);
    std::vector<uint32_t> columns;
    Block& out = built[b];
    const uint32_t end = std::min<uint32_t>(n, static_cast<uint32_t>(b + 1) * kBlockRows);
    for (uint32_t j = static_cast<uint32_t>(b) * kBlockRows; j < end; ++j) {
      columns.clear();
      for (uint32_t e = m_transpose.row_start[j]; e < m_transpose.row_start[j + 1]; ++e) {
        const uint32_t r = m_transpose.column[e];
        const double w = m_transpose.value[e];
        for (uint32_t f = m.row_start[r]; f < m.row_start[r + 1]; ++f) {
          const uint32_t k = m.column[f];
          if (!touched[k]) {
            touched[k] = 1;
            columns.push_back(k);
          }
          sum[k] += w * m.value[f];
        }
      }
      std::sort(columns.begin(), columns.end());
      out.row_length.push_back(static_cast<uint32_t>(columns.size()));
      for (uint32_t k : columns) {
        out.column.push_back(k);
        out.value.push_back(static_cast<float>(sum[k]));
        sum[k] = 0.0;
        touched[k] = 0;
      }
    }
  });
  SparseMatrix result;
  result.columns = n;
  for (const Block& block : built) {
    size_t e = 0;
    for (uint32_t length : block.row_length) {
      result.column.insert(result.column.end(), block.column.begin() + e, block.column.begin() + e + length);
      result.value.insert(result.value.end(), block.value.begin() + e, block.value.begin() + e + length);
      e += length;
      result.end_row();
    }
  }
  return result;
}

namespace {

void multiply_rows(const SparseMatrix& m, std::span<const glm::vec3> x, uint32_t begin, uint32_t end,
                   std::vector<glm::dvec3>& y) {
  for (uint32_t r = begin; r < end; ++r)
    for (uint32_t e = m.row_start[r]; e < m.row_start[r + 1]; ++e)
      y[r] += double{m.value[e]} * glm::dvec3(x[m.column[e]]);
}

}  // namespace

std::vector<glm::dvec3> multiply(const SparseMatrix& m, std::span<const glm::vec3> x) {
  if (x.size() != m.columns) throw internal_error("M·x with {} values for {} columns", x.size(), m.columns);
  std::vector<glm::dvec3> y(m.rows, glm::dvec3(0.0));
  multiply_rows(m, x, 0, m.rows, y);
  return y;
}

std::vector<glm::dvec3> multiply(const SparseMatrix& m, std::span<const glm::vec3> x, ThreadPool& pool) {
  if (x.size() != m.columns) throw internal_error("M·x with {} values for {} columns", x.size(), m.columns);
  std::vector<glm::dvec3> y(m.rows, glm::dvec3(0.0));
  constexpr uint32_t kBlockRows = 16384;
  pool.parallel_for(0, (m.rows + kBlockRows - 1) / kBlockRows, [&](size_t b) {
    multiply_rows(m, x, uint32_t(b * kBlockRows), std::min(m.rows, uint32_t((b + 1) * kBlockRows)), y);
  });
  return y;
}

}  // namespace rayfold
