#version 450
// Object raster for rendering-matrix capture. The depth pre-pass and every capture pass run
// this same shader on the same inputs, so their depths agree and a LESS_OR_EQUAL test keeps
// exactly the visible pixels. (`invariant gl_Position` would say so explicitly, but glslang
// puts it on a block member, which this validation layer flags.) The affine chart transform
// maps the mesh's uvs into the chart's texture.
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;

layout(push_constant) uniform Object {
  mat4 clip_from_object;
  vec4 uv_row0;  // u' = dot(uv_row0.xyz, (u, v, 1))
  vec4 uv_row1;  // v' = dot(uv_row1.xyz, (u, v, 1))
} object;

layout(location = 0) out vec2 chart_uv;

void main() {
  gl_Position = object.clip_from_object * vec4(position, 1.0);
  vec3 h = vec3(uv, 1.0);
  chart_uv = vec2(dot(object.uv_row0.xyz, h), dot(object.uv_row1.xyz, h));
}
