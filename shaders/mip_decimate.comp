#version 450
// One MIP level from the one above it by 2×2 averaging over the chart's used region, texels past
// it replicated from the nearest used one: infer's build_used_region_mips on the GPU, so the
// player samples exactly the chain the textures were inferred for.
#extension GL_GOOGLE_include_directive : require
#include "mip_decimate.glsl"
layout(local_size_x = kGroupSize, local_size_y = kGroupSize) in;
layout(std430, binding = 0) buffer Chain { vec4 texels[]; } chain;

vec4 fine(uint x, uint y) { return chain.texels[params.fine_offset + y * params.fine_width + x]; }

void main() {
  const uvec2 p = gl_GlobalInvocationID.xy;
  if (p.x >= params.coarse_width || p.y >= params.coarse_height) return;
  const uvec2 q = min(p, uvec2(params.used_w, params.used_h) - 1);
  // Indices past the last used fine texel are clamped onto it: the odd-size extension.
  const uint x0 = min(2 * q.x, params.fine_used_w - 1), x1 = min(2 * q.x + 1, params.fine_used_w - 1);
  const uint y0 = min(2 * q.y, params.fine_used_h - 1), y1 = min(2 * q.y + 1, params.fine_used_h - 1);
  const vec4 sum = fine(x0, y0) + fine(x1, y0) + fine(x0, y1) + fine(x1, y1);
  chain.texels[params.coarse_offset + p.y * params.coarse_width + p.x] = 0.25 * sum;
}
