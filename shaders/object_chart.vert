#version 450
#extension GL_GOOGLE_include_directive : require
// The object raster's vertex shader: the mesh's uvs mapped into the chart's texture by its
// affine transform. The depth pre-pass and every later pass over it run this same shader on the
// same inputs, so their depths agree and a LESS_OR_EQUAL test keeps exactly the visible pixels.
// (`invariant gl_Position` would say so explicitly, but glslang puts it on a block member, which
// this validation layer flags.)
#include "object_raster.glsl"

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;

layout(location = 0) out vec2 chart_uv;

void main() {
  gl_Position = object.clip_from_object * vec4(position, 1.0);
  vec3 h = vec3(uv, 1.0);
  chart_uv = vec2(dot(object.uv_row0.xyz, h), dot(object.uv_row1.xyz, h));
}
