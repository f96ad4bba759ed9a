// A reflector's uniforms (object_reflector.vert/.frag), mirrored by gpu::ReflectorUniforms
// (engine/gpu/reflector_shading.h, which static_asserts its size and offsets against this
// std140 layout): placement, eye, both maps' impostors (shape codes of impostor.glsl) and
// Schlick's terms.
layout(std140, binding = 1) uniform Reflector {
  mat4 world_from_object;    // offset 0
  vec4 normal_row0;          // offset 64: world normal = (dot(normal_row_i.xyz, n))
  vec4 normal_row1;          // offset 80
  vec4 normal_row2;          // offset 96
  vec4 eye;                  // offset 112: xyz the viewpoint; w the MIP bias of the lookups
  vec4 local_impostor;       // offset 128: xyz centre, w shape
  vec4 local_half_extent;    // offset 144: xyz; w 1 where a local map is drawn
  vec4 local_origin;         // offset 160: xyz; w 1 where hull triangles read the distant map alone
  vec4 distant_impostor;     // offset 176
  vec4 distant_half_extent;  // offset 192
  vec4 distant_origin;       // offset 208
  vec4 f0;                   // offset 224: rgb, Schlick's reflectance at normal incidence
  vec4 f90;                  // offset 240: rgb, at grazing incidence
} reflector;                 // 256 bytes

const uint kSchlickTableSize = 256;  // (1 − cos θ)⁵ at cos θ = i / (size − 1)
