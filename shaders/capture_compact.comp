#version 450
// Compacts one capture rendering on the device: every pixel whose probe weight is non-zero
// becomes one (pixel, texel id, weight) entry, so only the few covered texels' rows travel
// back instead of the whole float target. Entry order depends on scheduling; the host sorts.
#extension GL_GOOGLE_include_directive : require
#include "capture_compact.glsl"
layout(local_size_x = kGroupSize, local_size_y = kGroupSize) in;
layout(binding = 0, rgba32f) uniform readonly image2D capture_image;
layout(std430, binding = 1) buffer Entries { uvec4 entries[]; };
layout(std430, binding = 2) buffer Counters { uint entry_count; uint conflicts; };

uint check_code(uint id) { return ((id * 2654435761u) >> 16) & 0xFFFFu; }

void main() {
  if (gl_GlobalInvocationID.x >= params.w || gl_GlobalInvocationID.y >= params.h) return;
  uvec2 p = gl_GlobalInvocationID.xy + uvec2(params.x0, params.y0);
  vec4 v = imageLoad(capture_image, ivec2(p));
  if (!(v.r > 0.0)) return;
  // Identifiers are interpolated constants: they come back near-integral unless two probed
  // neighbourhoods met in one footprint, which the check channel then exposes.
  float lo = round(v.g), hi = round(v.b);
  uint id = uint(lo) | (uint(hi) << 16);
  bool clean = abs(v.g - lo) < 0.25 && abs(v.b - hi) < 0.25 && abs(v.a - float(check_code(id))) < 0.25;
  if (!clean) { atomicAdd(conflicts, 1u); return; }
  uint slot = atomicAdd(entry_count, 1u);
  entries[slot] = uvec4(p.y * params.width + p.x, id, floatBitsToUint(v.r), 0u);
}
