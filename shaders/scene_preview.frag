#version 450
// Lambert shading under the scene's point lights plus a little ambient: a quick look at a
// scene and camera, not a render (mirrors and glass show their base colour).
#extension GL_GOOGLE_include_directive : require
#include "scene_preview.glsl"
layout(location = 0) in vec3 world_position;
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec2 uv;

layout(std140, binding = 0) uniform Frame { FrameUniforms frame; };
layout(std140, binding = 1) uniform Material { MaterialUniforms material; };

layout(binding = 2) uniform sampler2D base_color_texture;

layout(location = 0) out vec4 color;

void main() {
  vec3 albedo = material.base_color.rgb;
  if (material.has_texture.x != 0) albedo *= texture(base_color_texture, uv).rgb;
  vec3 n = normalize(world_normal);
  vec3 to_eye = frame.camera_position.xyz - world_position;
  if (dot(n, to_eye) < 0.0) n = -n;  // two-sided: thin walls and open surfaces
  vec3 irradiance = frame.ambient.rgb;
  for (int i = 0; i < frame.light_count.x; ++i) {
    vec3 l = frame.light_position[i].xyz;
    float falloff = 1.0;
    if (frame.light_position[i].w > 0.5) {
      l -= world_position;
      falloff = 1.0 / max(dot(l, l), 1e-4);
    }
    irradiance += frame.light_radiance[i].rgb * falloff * max(dot(n, normalize(l)), 0.0);
  }
  color = vec4(albedo / 3.14159265 * irradiance + material.emissive.rgb, 1.0);
}
