#version 450
#extension GL_GOOGLE_include_directive : require
// A reflector played back (docs/design.md, "Environment maps"): object_chart.vert's position and
// chart coordinates for its diffuse texture, and the world position and normal for
// object_reflector.frag's lookups. The position is computed as in object_chart.vert, so the
// depth pre-pass holds.
#include "object_raster.glsl"
#include "reflector.glsl"

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;

layout(location = 0) out vec2 chart_uv;
layout(location = 1) out vec3 world_position;
layout(location = 2) out vec3 world_normal;

void main() {
  gl_Position = object.clip_from_object * vec4(position, 1.0);
  vec3 h = vec3(uv, 1.0);
  chart_uv = vec2(dot(object.uv_row0.xyz, h), dot(object.uv_row1.xyz, h));
  world_position = (reflector.world_from_object * vec4(position, 1.0)).xyz;
  world_normal = vec3(dot(reflector.normal_row0.xyz, normal), dot(reflector.normal_row1.xyz, normal),
                      dot(reflector.normal_row2.xyz, normal));
}
