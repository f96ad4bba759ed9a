// The solver kernels' interface (solve_*.comp), mirrored by engine/infer/solve_kernels.cpp (the
// *Params structs, with static_asserts on their layouts; the constants through the generated
// shaders/constants.h). Each kernel declares its own push-constant block holding its struct.

// Rows per slice of the sliced-ELL matrix (DeviceSparseMatrix::kSliceHeight).
const uint kSliceHeight = 32;
const uint kMultiplyGroupSize = 64;  // solve_multiply.comp's local size: one invocation per row
const uint kVectorGroupSize = 256;   // solve_combine, _diagonal and _dot: one invocation per element
// Elements each solve_dot.comp invocation loads: a workgroup reduces
// kVectorGroupSize · kDotPerInvocation of them.
const uint kDotPerInvocation = 16;

// Workgroups dispatched before this one (group_offset) let a dispatch be split at the device limit.
struct MultiplyParams {
  uint first_row;     // the chunk's first row in y
  uint row_count;     // rows in the chunk
  uint group_offset;
};

struct CombineParams {
  vec4 a;
  vec4 b;
  uint count;
  uint group_offset;
};

struct DiagonalParams {
  float a;
  float b;
  uint count;
  uint group_offset;
};

struct DotParams {
  uint count;
  uint group_offset;
  uint weighted;  // 0: w is not read
};
