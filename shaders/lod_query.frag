#version 450
// Writes the device's own LOD for each pixel (textureQueryLod), so tests can model trilinear
// filtering with the LOD the sampler really used.
layout(binding = 0) uniform sampler2D tex;
layout(location = 0) in vec2 uv;
layout(location = 0) out vec4 color;

void main() { color = vec4(textureQueryLod(tex, uv), 0.0, 1.0); }
