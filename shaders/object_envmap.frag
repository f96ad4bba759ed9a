#version 450
#extension GL_GOOGLE_include_directive : require
// The cube map as the sampler returns it, unchanged, into a float target: with capture's probe
// maps it carries (weight, id low, id high, check); with any map x it is the render A·x predicts.
// Per fragment, the view ray reflected about the interpolated normal meets the impostor, and the
// hit minus the map's origin is the lookup vector. (Per vertex, as the thesis has it, the
// interpolated vector folds over where the reflection turns fast across a triangle, at
// silhouettes and a vase's neck, and pixels far apart read one texel.) Seamless cube filtering
// draws on the faces across an edge.
#include "impostor.glsl"
#include "object_envmap.glsl"

layout(binding = 0) uniform samplerCube environment;
layout(location = 0) in vec3 world_position;
layout(location = 1) in vec3 world_normal;
layout(location = 0) out vec4 color;

void main() {
  vec3 r = reflect(world_position - texgen.eye.xyz, normalize(world_normal));
  vec3 exit = impostor_exit(world_position, r, texgen.impostor.xyz, uint(texgen.impostor.w), texgen.half_extent.xyz);
  vec3 lookup = exit - texgen.origin.xyz;
  color = texture(environment, lookup, texgen.half_extent.w);
}
