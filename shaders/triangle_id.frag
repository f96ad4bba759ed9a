#version 450
// Writes the scene-wide triangle number + 1 to an R32_UINT target (0 stays "no triangle"), so one
// depth-tested render tells which triangle of which object is visible at each pixel centre.
#extension GL_GOOGLE_include_directive : require
#include "triangle_id.glsl"

layout(location = 0) out uint id;

void main() { id = object.first_triangle + uint(gl_PrimitiveID) + 1u; }
