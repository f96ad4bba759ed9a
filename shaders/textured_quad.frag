#version 450
// Writes the sampler's result unchanged to a float target, so tests see its exact weights.
layout(binding = 0) uniform sampler2D tex;
layout(location = 0) in vec2 uv;
layout(location = 0) out vec4 color;

void main() { color = texture(tex, uv); }
