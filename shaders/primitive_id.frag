#version 450
// Writes gl_PrimitiveID + 1 to an R32_UINT target (0 stays "no triangle").
layout(location = 0) in vec2 uv;
layout(location = 0) out uint id;

void main() { id = uint(gl_PrimitiveID) + 1u; }
