#version 450
// Depth pre-pass: depth is what matters; the colour target is cleared again before capture.
layout(location = 0) out vec4 color;
void main() { color = vec4(0.0); }
