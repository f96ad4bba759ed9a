#version 450
// One pyramid level added onto the running sum of a layer (a leaf texture is the sum of one
// image per level: docs/design.md, "Texture compression"). The first level of a sum copies
// instead of adding.
#extension GL_GOOGLE_include_directive : require
#include "level_add.glsl"
layout(local_size_x = kGroupSize) in;
layout(std430, binding = 0) readonly buffer Level { float v[]; } level;
layout(std430, binding = 1) buffer Sum { float v[]; } sum;

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= params.count) return;
  sum.v[i] = params.first != 0 ? level.v[i] : sum.v[i] + level.v[i];
}
