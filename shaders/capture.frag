#version 450
// The sampler's output, unchanged, into a float target: with probe textures it carries
// (weight, id low, id high, check); with any texture x it is the real render that A·x predicts.
layout(binding = 0) uniform sampler2D tex;
layout(location = 0) in vec2 chart_uv;
layout(location = 0) out vec4 color;

void main() { color = texture(tex, chart_uv); }
