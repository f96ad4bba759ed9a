// The object raster's push constants (object_chart.vert), mirrored by gpu::ObjectPushConstants
// (engine/gpu/object_raster.h, which static_asserts its size and offsets against this layout).
layout(push_constant) uniform Object {
  mat4 clip_from_object;  // offset 0
  vec4 uv_row0;           // offset 64: u' = dot(uv_row0.xyz, (u, v, 1))
  vec4 uv_row1;           // offset 80: v' = dot(uv_row1.xyz, (u, v, 1))
} object;                 // 96 bytes
