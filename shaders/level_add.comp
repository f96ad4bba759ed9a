#version 450
// One pyramid level added onto the running sum of a layer (a leaf texture is the sum of one
// image per level: docs/design.md, "Texture compression"). The first level of a sum copies
// instead of adding.
layout(local_size_x = 256) in;
layout(std430, binding = 0) readonly buffer Level { float v[]; } level;
layout(std430, binding = 1) buffer Sum { float v[]; } sum;
layout(push_constant) uniform Params { uint count; uint first; } params;

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= params.count) return;
  sum.v[i] = params.first != 0 ? level.v[i] : sum.v[i] + level.v[i];
}
