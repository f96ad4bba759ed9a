#version 450
// y = M·x over one chunk of a sliced-ELL sparse matrix (engine/infer/device_sparse_matrix.h),
// one invocation per row, RGB in xyz: each row sums its slots in a fixed order, so the product
// is deterministic and needs no atomics.
#extension GL_GOOGLE_include_directive : require
#include "solve.glsl"
layout(local_size_x = kMultiplyGroupSize) in;

layout(std430, binding = 0) readonly buffer Slices { uvec2 slice[]; };  // first entry, width
layout(std430, binding = 1) readonly buffer Columns { uint column[]; };
layout(std430, binding = 2) readonly buffer Weights { float weight[]; };
layout(std430, binding = 3) readonly buffer X { vec4 x[]; };
layout(std430, binding = 4) writeonly buffer Y { vec4 y[]; };
layout(push_constant) uniform Push { MultiplyParams params; };

void main() {
  const uint row = (params.group_offset + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
  if (row >= params.row_count) return;
  const uvec2 s = slice[row / kSliceHeight];
  uint e = s.x + row % kSliceHeight;
  vec4 sum = vec4(0.0);
  for (uint k = 0; k < s.y; ++k, e += kSliceHeight) sum += weight[e] * x[column[e]];
  y[params.first_row + row] = sum;
}
