#version 450
// y += d·(a·t + b·w) elementwise: the range penalty's diagonal term Σ d·(x − t)², whose weight d
// is non-zero only on texels outside [0,1] and whose target t is the bound they crossed.
#extension GL_GOOGLE_include_directive : require
#include "solve.glsl"
layout(local_size_x = kVectorGroupSize) in;

layout(std430, binding = 0) readonly buffer D { vec4 d[]; };
layout(std430, binding = 1) readonly buffer T { vec4 t[]; };
layout(std430, binding = 2) readonly buffer W { vec4 w[]; };
layout(std430, binding = 3) buffer Y { vec4 y[]; };
layout(push_constant) uniform Push { DiagonalParams params; };

void main() {
  const uint i = (params.group_offset + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
  if (i < params.count) y[i] += d[i] * (params.a * t[i] + params.b * w[i]);
}
