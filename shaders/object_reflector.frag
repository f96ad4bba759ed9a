#version 450
#extension GL_GOOGLE_include_directive : require
// A reflector played back: its diffuse texture plus F(θ) · (local over distant), the incident
// specular radiance of its layered environment maps (thesis 5.7) times Schlick's Fresnel term
// through a table (Heidrich & Seidel). Per fragment, as in capture (object_envmap.frag), the view
// ray reflected about the interpolated normal meets each map's impostor; the hit minus the map's
// origin is its lookup vector. The local map is premultiplied (rgb · coverage, coverage): over
// the distant map it is local.rgb + (1 − local.a) · distant.
#include "impostor.glsl"
#include "reflector.glsl"

layout(binding = 0) uniform sampler2D diffuse;
layout(binding = 2) uniform samplerCube local_map;
layout(binding = 3) uniform samplerCube distant_map;
layout(binding = 4) uniform sampler2D schlick;  // kSchlickTableSize × 1
layout(std430, binding = 5) readonly buffer Hull { uint on_hull[]; } hull;  // per triangle

layout(location = 0) in vec2 chart_uv;
layout(location = 1) in vec3 world_position;
layout(location = 2) in vec3 world_normal;
layout(location = 0) out vec4 color;

void main() {
  vec3 n = normalize(world_normal);
  vec3 v = world_position - reflector.eye.xyz;
  vec3 r = reflect(v, n);
  float bias = reflector.eye.w;
  vec3 exit = impostor_exit(world_position, r, reflector.distant_impostor.xyz, uint(reflector.distant_impostor.w),
                            reflector.distant_half_extent.xyz);
  vec3 incident = texture(distant_map, exit - reflector.distant_origin.xyz, bias).rgb;
  bool local = reflector.local_half_extent.w > 0.5 &&
               !(reflector.local_origin.w > 0.5 && hull.on_hull[gl_PrimitiveID] != 0u);
  if (local) {
    exit = impostor_exit(world_position, r, reflector.local_impostor.xyz, uint(reflector.local_impostor.w),
                         reflector.local_half_extent.xyz);
    vec4 l = texture(local_map, exit - reflector.local_origin.xyz, bias);
    incident = l.rgb + (1.0 - l.a) * incident;
  }
  float cos_theta = clamp(dot(n, -normalize(v)), 0.0, 1.0);
  const float n1 = float(kSchlickTableSize - 1);
  float s = texture(schlick, vec2((cos_theta * n1 + 0.5) / float(kSchlickTableSize), 0.5)).r;
  vec3 f = reflector.f0.rgb + (reflector.f90.rgb - reflector.f0.rgb) * s;
  vec4 base = texture(diffuse, chart_uv);
  color = vec4(base.rgb + f * incident, base.a);
}
