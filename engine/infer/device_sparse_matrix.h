#pragma once
// A SparseMatrix on the device in sliced ELL form for y = M·x with one invocation per row:
// rows go in slices of kSliceHeight, each slice padded with zero weights to its longest row and
// stored slot-major, so neighbouring invocations read neighbouring words and no row spills.
// A single ELL width would pad Aᵀ's rows (texels seen by anything from 0 to hundreds of pixels)
// to the longest one; per-slice widths pad only within 32 neighbouring rows.

#include <cstdint>
#include <vector>

#include "engine/gpu/buffer.h"
#include "engine/infer/sparse_matrix.h"

namespace rayfold {

class DeviceSparseMatrix {
 public:
  static constexpr uint32_t kSliceHeight = 32;  // a multiple of every subgroup size we meet

  // Consecutive slices go into chunks whose buffers each stay within max_binding_bytes (at most
  // the device's max_storage_range).
  DeviceSparseMatrix(gpu::Context& context, const SparseMatrix& m, uint64_t max_binding_bytes);

  struct Chunk {
    uint32_t first_row = 0;
    uint32_t row_count = 0;
    gpu::Buffer slices;   // uvec2 per slice: first entry (within the chunk), width
    gpu::Buffer columns;  // uint per stored entry
    gpu::Buffer weights;  // float per stored entry
  };
  const std::vector<Chunk>& chunks() const { return chunks_; }
  uint32_t rows() const { return rows_; }
  uint32_t columns() const { return columns_; }
  uint64_t nonzeros() const { return nonzeros_; }
  uint64_t stored_entries() const { return stored_entries_; }  // nonzeros plus padding
  uint64_t slice_count() const { return slice_count_; }

 private:
  std::vector<Chunk> chunks_;
  uint32_t rows_ = 0;
  uint32_t columns_ = 0;
  uint64_t nonzeros_ = 0;
  uint64_t stored_entries_ = 0;
  uint64_t slice_count_ = 0;
};

}  // namespace rayfold
