#version 450
// The supersampled frame to display pixels with the shared Gaussian pixel filter (as
// infer's filter_image_to_display, normalized over the taps inside the frame), then the
// final gamma and 8-bit quantization of codec::display_bytes. Writes the linear frame too.
#extension GL_GOOGLE_include_directive : require
#include "display_filter.glsl"
layout(local_size_x = kGroupSize, local_size_y = kGroupSize) in;
layout(binding = 0, rgba32f) uniform readonly image2D frame;
layout(binding = 1, rgba8) uniform writeonly image2D display;
layout(std430, binding = 2) readonly buffer Weights { float w[]; } weights;  // size × size taps
layout(std430, binding = 3) writeonly buffer Linear { vec4 pixels[]; } linear;

void main() {
  const ivec2 P = ivec2(gl_GlobalInvocationID.xy);
  if (P.x >= int(params.width) || P.y >= int(params.height)) return;
  const ivec2 extent = imageSize(frame);
  const ivec2 origin = P * params.supersampling + params.first;
  vec3 sum = vec3(0.0);
  float covered = 0.0;
  for (int j = 0; j < params.size; ++j)
    for (int i = 0; i < params.size; ++i) {
      const ivec2 q = origin + ivec2(i, j);
      if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, extent))) continue;
      const float w = weights.w[j * params.size + i];
      covered += w;
      sum += w * imageLoad(frame, q).rgb;
    }
  const vec3 v = covered > 0.0 ? sum / covered : vec3(0.0);
  linear.pixels[P.y * int(params.width) + P.x] = vec4(v, 1.0);
  const vec3 encoded = pow(clamp(v, 0.0, 1.0), vec3(params.inverse_gamma));
  imageStore(display, P, vec4(round(255.0 * encoded) / 255.0, 1.0));
}
