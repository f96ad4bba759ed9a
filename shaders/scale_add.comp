#version 450
// y[i] = a * x[i] + b: the smallest compute pass, used to check device round trips.
#extension GL_GOOGLE_include_directive : require
#include "scale_add.glsl"
layout(local_size_x = kGroupSize) in;
layout(std430, binding = 0) readonly buffer Input { float x[]; };
layout(std430, binding = 1) writeonly buffer Output { float y[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i < params.count) y[i] = params.a * x[i] + params.b;
}
