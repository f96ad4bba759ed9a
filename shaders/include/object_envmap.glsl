// Environment-mapped rendering's uniforms (object_envmap.vert/.frag), mirrored by
// gpu::EnvironmentTexgen (engine/gpu/object_raster.h, which static_asserts its size and offsets
// against this std140 layout).
layout(std140, binding = 1) uniform Texgen {
  mat4 world_from_object;  // offset 0
  vec4 normal_row0;        // offset 64: world normal = (dot(normal_row_i.xyz, n))
  vec4 normal_row1;        // offset 80
  vec4 normal_row2;        // offset 96
  vec4 eye;                // offset 112: xyz, the viewpoint in world space
  vec4 impostor;           // offset 128: xyz its centre, w its shape (impostor.glsl)
  vec4 half_extent;        // offset 144: xyz; w the MIP bias of the lookup (glossy reflectors)
  vec4 origin;             // offset 160: xyz, the cube map's origin
} texgen;                  // 176 bytes
