#version 450
// Partial sums of Σ x·y (or Σ x·y·w) per colour channel: workgroup g reduces elements
// [g·4096, (g+1)·4096) in a fixed order (16 strided loads per invocation, then a shared-memory
// tree), so the partials and the CPU's ordered sum of them are bit-reproducible.
#extension GL_GOOGLE_include_directive : require
#include "solve.glsl"
layout(local_size_x = kVectorGroupSize) in;

layout(std430, binding = 0) readonly buffer X { vec4 x[]; };
layout(std430, binding = 1) readonly buffer Y { vec4 y[]; };
layout(std430, binding = 2) readonly buffer W { vec4 w[]; };
layout(std430, binding = 3) writeonly buffer Partial { vec4 partial[]; };
layout(push_constant) uniform Push { DotParams params; };

shared vec4 sums[gl_WorkGroupSize.x];

void main() {
  const uint group = params.group_offset + gl_WorkGroupID.x;
  const uint lid = gl_LocalInvocationID.x;
  uint i = group * gl_WorkGroupSize.x * kDotPerInvocation + lid;
  vec4 sum = vec4(0.0);
  for (uint k = 0; k < kDotPerInvocation; ++k, i += gl_WorkGroupSize.x) {
    if (i < params.count) {
      vec4 term = x[i] * y[i];
      if (params.weighted != 0) term *= w[i];
      sum += term;
    }
  }
  sums[lid] = sum;
  barrier();
  for (uint stride = gl_WorkGroupSize.x / 2; stride > 0; stride /= 2) {
    if (lid < stride) sums[lid] += sums[lid + stride];
    barrier();
  }
  if (lid == 0) partial[group] = sums[0];
}
