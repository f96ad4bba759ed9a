#version 450
// Level 0 of an object's texture from its decoded level images (thesis 4.6;
// docs/design.md, "Texture compression"): per lighting layer the pyramid's levels added (a leaf is
// the sum of one image per level, added in order as codec::reconstruct_leaf does), each layer
// raised from the coded gamma domain back to linear radiance, the two layers summed, and texels
// past the chart's used region replicated from the nearest used one, as build_used_region_mips does
// on the CPU. One pass: each level is read once and nothing intermediate is written. With --blend
// several samples' textures are accumulated with their weights.
#extension GL_GOOGLE_include_directive : require
#include "texture_compose.glsl"

layout(local_size_x = kGroupSize, local_size_y = kGroupSize) in;

// Up to kLevels images per layer, top level first; a layer with more levels gets its finest
// ones pre-summed into the last slot (level_add.comp). Unused slots hold a dummy buffer.
#if kLevels != 8
#error "the LEVEL() list and diffuse() / specular() below spell out 8 slots per layer"
#endif
#define LEVEL(n) layout(std430, binding = n) readonly buffer Level##n { float v[]; } level##n;
LEVEL(0) LEVEL(1) LEVEL(2) LEVEL(3) LEVEL(4) LEVEL(5) LEVEL(6) LEVEL(7)
LEVEL(8) LEVEL(9) LEVEL(10) LEVEL(11) LEVEL(12) LEVEL(13) LEVEL(14) LEVEL(15)
layout(std430, binding = 16) buffer Chain { vec4 texels[]; } chain;

#define RGB(n, s) vec3(level##n.v[s], level##n.v[s + 1], level##n.v[s + 2])
#define ADD(n, first, count) if (count > n - first) sum += RGB(n, s);

// gamma_decode(max(v, 0)) of engine/image/color.h.
vec3 decode(vec3 v) { return pow(max(v, vec3(0.0)), vec3(params.gamma)); }

vec3 diffuse(uint s) {
  vec3 sum = RGB(0, s);
  ADD(1, 0, params.diffuse_levels) ADD(2, 0, params.diffuse_levels) ADD(3, 0, params.diffuse_levels)
  ADD(4, 0, params.diffuse_levels) ADD(5, 0, params.diffuse_levels) ADD(6, 0, params.diffuse_levels)
  ADD(7, 0, params.diffuse_levels)
  return sum;
}

vec3 specular(uint s) {
  vec3 sum = RGB(8, s);
  ADD(9, 8, params.specular_levels) ADD(10, 8, params.specular_levels) ADD(11, 8, params.specular_levels)
  ADD(12, 8, params.specular_levels) ADD(13, 8, params.specular_levels) ADD(14, 8, params.specular_levels)
  ADD(15, 8, params.specular_levels)
  return sum;
}

void main() {
  const uvec2 p = gl_GlobalInvocationID.xy;
  if (p.x >= params.width || p.y >= params.height) return;
  const uvec2 q = min(p, uvec2(params.used_width, params.used_height) - 1);
  const uint s = (q.y * params.width + q.x) * 3;
  vec3 linear = vec3(0.0);
  if (params.diffuse_levels > 0) linear += decode(diffuse(s));
  if (params.specular_levels > 0) linear += decode(specular(s));
  const uint o = p.y * params.width + p.x;
  const vec3 value = params.weight * linear;
  chain.texels[o] = vec4(params.accumulate != 0 ? chain.texels[o].rgb + value : value, 1.0);
}
