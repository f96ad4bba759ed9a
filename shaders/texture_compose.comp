#version 450
// Level 0 of an object's texture from its coded layer sums (thesis 4.6): each layer raised
// from the coded gamma domain back to linear radiance, the diffuse and specular layers summed,
// and texels past the chart's used region replicated from the nearest used one, as
// build_used_region_mips does on the CPU. With --blend several samples' textures are
// accumulated with their weights.
layout(local_size_x = 16, local_size_y = 16) in;
layout(std430, binding = 0) readonly buffer Diffuse { float rgb[]; } diffuse;
layout(std430, binding = 1) readonly buffer Specular { float rgb[]; } specular;
layout(std430, binding = 2) buffer Chain { vec4 texels[]; } chain;
layout(push_constant) uniform Params {
  uint width, height, used_width, used_height;
  float gamma, weight;
  uint layers;      // bit 0: diffuse present, bit 1: specular present
  uint accumulate;  // add onto the chain's level 0 instead of writing it
} params;

// gamma_decode(max(v, 0)) of engine/image/color.h.
vec3 decode(vec3 v) { return pow(max(v, vec3(0.0)), vec3(params.gamma)); }

void main() {
  const uvec2 p = gl_GlobalInvocationID.xy;
  if (p.x >= params.width || p.y >= params.height) return;
  const uvec2 q = min(p, uvec2(params.used_width, params.used_height) - 1);
  const uint s = (q.y * params.width + q.x) * 3;
  vec3 linear = vec3(0.0);
  if ((params.layers & 1u) != 0) linear += decode(vec3(diffuse.rgb[s], diffuse.rgb[s + 1], diffuse.rgb[s + 2]));
  if ((params.layers & 2u) != 0) linear += decode(vec3(specular.rgb[s], specular.rgb[s + 1], specular.rgb[s + 2]));
  const uint o = p.y * params.width + p.x;
  const vec4 value = vec4(params.weight * linear, 1.0);
  chain.texels[o] = params.accumulate != 0 ? vec4(chain.texels[o].rgb + value.rgb, 1.0) : value;
}
