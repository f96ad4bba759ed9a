#version 450
// The object's texture as the sampler returns it, unchanged, into a float target: with capture's
// probe textures it carries (weight, id low, id high, check); with any texture x it is the real
// render that A·x predicts, which the reference raster and playback draw.
layout(binding = 0) uniform sampler2D tex;
layout(location = 0) in vec2 chart_uv;
layout(location = 0) out vec4 color;

void main() { color = texture(tex, chart_uv); }
