#version 450
#extension GL_GOOGLE_include_directive : require
// The cube map as the sampler returns it along the interpolated lookup vector, unchanged, into a
// float target: with capture's probe maps it carries (weight, id low, id high, check); with any
// map x it is the render A·x predicts. Seamless cube filtering draws on the faces across an edge.
#include "object_envmap.glsl"

layout(binding = 0) uniform samplerCube environment;
layout(location = 0) in vec3 lookup;
layout(location = 0) out vec4 color;

void main() { color = texture(environment, lookup, texgen.half_extent.w); }
