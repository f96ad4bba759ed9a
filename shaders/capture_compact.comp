#version 450
// Compacts one capture rendering on the device: every non-zero probe weight of a selected pixel
// becomes one (pixel, texel id, weight) entry, so only the few covered texels' rows
// travel back instead of the whole float target. Passes of one submission append to the same
// entries; their order depends on scheduling, and the host sorts. A pixel where two probed
// neighbourhoods met is flagged instead: its row is incomplete in this pass set.
#extension GL_GOOGLE_include_directive : require
#include "capture_compact.glsl"
layout(local_size_x = kGroupSize, local_size_y = kGroupSize) in;
layout(binding = 0, rgba32f) uniform readonly image2D capture_image;
layout(std430, binding = 1) buffer Entries { uvec4 entries[]; };
layout(std430, binding = 2) buffer Counters { uint entry_count; uint conflicts; };
layout(std430, binding = 3) readonly buffer Selected { uint selected[]; };  // per pixel: nonzero if captured here
layout(std430, binding = 4) buffer Conflicted { uint conflicted[]; };       // per pixel: set on a collision

uint check_code(uint id) { return ((id * 2654435761u) >> 16) & 0xFFFFu; }

void flag_conflict(uint pixel) {
  conflicted[pixel] = 1u;
  atomicAdd(conflicts, 1u);
}

void append(uint pixel, uint id, float weight) {
  uint slot = atomicAdd(entry_count, 1u);
  if (slot < params.capacity) entries[slot] = uvec4(pixel, id, floatBitsToUint(weight), params.pass);
}

// Identifiers are interpolated constants: they come back near-integral unless two probed
// neighbourhoods met in one footprint, which the check channel then exposes. The anisotropic
// filter's normalization scales a constant by 1 ± ε; over the thousands of texels of a grazing
// silhouette ε passed 0.25/65535 (demo-320: a table-stand pixel flagged at every spacing, up to
// one probe per level), so the tolerance grows with the value.
bool near_integral(float v, float n) { return abs(v - n) < 0.25 + 1e-5 * n; }

void main() {
  if (gl_GlobalInvocationID.x >= params.w || gl_GlobalInvocationID.y >= params.h) return;
  uvec2 p = gl_GlobalInvocationID.xy + uvec2(params.x0, params.y0);
  uint pixel = p.y * params.width + p.x;
  if (selected[pixel] == 0u) return;
  vec4 v = imageLoad(capture_image, ivec2(p));
  if (params.encoding == kEncodingClustered) {
    if (!(v.r > 0.0 || v.g > 0.0 || v.b > 0.0)) return;
    // Trilinear and bilinear filters return a constant's value exactly; a non-integral cell name
    // means two cells met, which these filters' spacings exclude.
    float cell = round(v.a);
    if (!(abs(v.a - cell) < 0.25)) {
      flag_conflict(pixel);
      return;
    }
    for (uint j = 0u; j < 3u; ++j)
      if (v[j] > 0.0) append(pixel, uint(cell) + j, v[j]);
    return;
  }
  if (params.encoding == kEncodingPaired) {
    // R and B weigh the cell's two probes, G names the cell among the pass's, A checks it; the
    // entry's id is 2·cell + probe, which the host maps to a column.
    if (!(v.r > 0.0 || v.b > 0.0)) return;
    float cell = round(v.g);
    if (!(near_integral(v.g, cell) && near_integral(v.a, float(check_code(uint(cell)))))) {
      flag_conflict(pixel);
      return;
    }
    if (v.r > 0.0) append(pixel, 2u * uint(cell), v.r);
    if (v.b > 0.0) append(pixel, 2u * uint(cell) + 1u, v.b);
    return;
  }
  if (!(v.r > 0.0)) return;
  float lo = round(v.g), hi = round(v.b);
  uint id = uint(lo) | (uint(hi) << 16);
  if (!(near_integral(v.g, lo) && near_integral(v.b, hi) && near_integral(v.a, float(check_code(id))))) {
    flag_conflict(pixel);
    return;
  }
  append(pixel, id, v.r);
}
