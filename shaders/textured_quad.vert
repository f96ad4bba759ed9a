#version 450
// Passes clip-space positions and texture coordinates straight through (conformance tests).
layout(location = 0) in vec4 clip_position;
layout(location = 1) in vec2 uv;
layout(location = 0) out vec2 out_uv;

void main() {
  gl_Position = clip_position;
  out_uv = uv;
}
