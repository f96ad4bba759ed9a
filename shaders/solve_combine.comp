#version 450
// y = a·x + b·y per colour channel: the vector updates of conjugate gradients.
#extension GL_GOOGLE_include_directive : require
#include "solve.glsl"
layout(local_size_x = kVectorGroupSize) in;

layout(std430, binding = 0) readonly buffer X { vec4 x[]; };
layout(std430, binding = 1) buffer Y { vec4 y[]; };
layout(push_constant) uniform Push { CombineParams params; };

void main() {
  const uint i = (params.group_offset + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
  if (i < params.count) y[i] = params.a * x[i] + params.b * y[i];
}
