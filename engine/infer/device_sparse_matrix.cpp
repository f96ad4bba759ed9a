#include "engine/infer/device_sparse_matrix.h"

#include <algorithm>

#include "engine/core/error.h"

namespace rayfold {
namespace {

gpu::Buffer storage_buffer(gpu::Context& context, std::span<const std::byte> bytes) {
  gpu::Buffer buffer(context, std::max<size_t>(bytes.size(), 4), vk::BufferUsageFlagBits::eStorageBuffer,
                     gpu::MemoryUse::DeviceLocal);
  buffer.upload(context, bytes);
  return buffer;
}

}  // namespace

DeviceSparseMatrix::DeviceSparseMatrix(gpu::Context& context, const SparseMatrix& m, uint64_t max_binding_bytes)
    : rows_(m.rows), columns_(m.columns), nonzeros_(m.nonzeros()) {
  max_binding_bytes = std::min(max_binding_bytes, context.info().max_storage_range);
  const uint64_t max_chunk_entries = max_binding_bytes / sizeof(uint32_t);
  const uint64_t max_chunk_slices = max_binding_bytes / (2 * sizeof(uint32_t));

  std::vector<uint32_t> slices, columns;
  std::vector<float> weights;
  uint32_t chunk_first_row = 0;
  const auto flush = [&](uint32_t end_row) {
    if (end_row == chunk_first_row) return;
    chunks_.push_back({.first_row = chunk_first_row,
                       .row_count = end_row - chunk_first_row,
                       .slices = storage_buffer(context, std::as_bytes(std::span(slices))),
                       .columns = storage_buffer(context, std::as_bytes(std::span(columns))),
                       .weights = storage_buffer(context, std::as_bytes(std::span(weights)))});
    slices.clear();
    columns.clear();
    weights.clear();
    chunk_first_row = end_row;
  };

  for (uint32_t slice_row = 0; slice_row < m.rows; slice_row += kSliceHeight) {
    const uint32_t slice_end = std::min(m.rows, slice_row + kSliceHeight);
    uint32_t width = 0;
    for (uint32_t r = slice_row; r < slice_end; ++r) width = std::max(width, m.row_length(r));
    const uint64_t entries = uint64_t{width} * kSliceHeight;
    if (entries > max_chunk_entries)
      throw internal_error("a slice of {} entries does not fit a {}-byte storage binding", entries, max_binding_bytes);
    if (columns.size() + entries > max_chunk_entries || slices.size() / 2 + 1 > max_chunk_slices) flush(slice_row);

    slices.push_back(static_cast<uint32_t>(columns.size()));
    slices.push_back(width);
    const size_t first = columns.size();
    columns.resize(first + entries, 0);
    weights.resize(first + entries, 0.0f);
    for (uint32_t r = slice_row; r < slice_end; ++r) {
      const uint32_t lane = r - slice_row;
      for (uint32_t k = 0; k < m.row_length(r); ++k) {
        const size_t slot = first + size_t{k} * kSliceHeight + lane;
        columns[slot] = m.column[m.row_start[r] + k];
        weights[slot] = m.value[m.row_start[r] + k];
      }
    }
    stored_entries_ += entries;
    ++slice_count_;
  }
  flush(m.rows);
}

}  // namespace rayfold
