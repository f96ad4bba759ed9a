#version 450
#extension GL_GOOGLE_include_directive : require
// Environment-mapped rendering (docs/design.md, "Environment maps"; thesis 5.4): per vertex the
// view ray reflected about the normal meets the impostor, and the hit minus the map's origin is
// the cube-map lookup vector, interpolated across the triangle. The position is computed as in
// object_chart.vert, so the depth pre-pass holds for these passes too.
#include "object_raster.glsl"
#include "object_envmap.glsl"

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;

layout(location = 0) out vec3 lookup;

void main() {
  gl_Position = object.clip_from_object * vec4(position, 1.0);
  vec3 p = (texgen.world_from_object * vec4(position, 1.0)).xyz;
  vec3 n = normalize(vec3(dot(texgen.normal_row0.xyz, normal), dot(texgen.normal_row1.xyz, normal),
                          dot(texgen.normal_row2.xyz, normal)));
  vec3 r = reflect(p - texgen.eye.xyz, n);
  lookup = impostor_exit(p, r) - texgen.origin.xyz;
}
