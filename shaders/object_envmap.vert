#version 450
#extension GL_GOOGLE_include_directive : require
// Environment-mapped rendering (docs/design.md, "Environment maps"; thesis 5.4): the vertex's
// world position and normal, interpolated for object_envmap.frag, which reflects the view ray
// per fragment. The position is computed as in object_chart.vert, so the depth pre-pass holds
// for these passes too.
#include "object_raster.glsl"
#include "object_envmap.glsl"

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;

layout(location = 0) out vec3 world_position;
layout(location = 1) out vec3 world_normal;

void main() {
  gl_Position = object.clip_from_object * vec4(position, 1.0);
  world_position = (texgen.world_from_object * vec4(position, 1.0)).xyz;
  world_normal = vec3(dot(texgen.normal_row0.xyz, normal), dot(texgen.normal_row1.xyz, normal),
                      dot(texgen.normal_row2.xyz, normal));
}
