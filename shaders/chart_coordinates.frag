#version 450
// Writes object_chart.vert's chart texture coordinates and the primitive (+1) per pixel, so a test can
// measure the texel-to-pixel stretch of a chart by finite differences within each triangle.
layout(location = 0) in vec2 chart_uv;
layout(location = 0) out vec4 color;

void main() { color = vec4(chart_uv, float(gl_PrimitiveID + 1), 1.0); }
