#version 450
// Preview raster of a scene: world-space normals and positions for simple Lambert lighting.
#extension GL_GOOGLE_include_directive : require
#include "scene_preview.glsl"
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;

layout(push_constant) uniform Push { PreviewObject object; };

layout(location = 0) out vec3 world_position;
layout(location = 1) out vec3 world_normal;
layout(location = 2) out vec2 out_uv;

void main() {
  gl_Position = object.clip_from_object * vec4(position, 1.0);
  world_position = (object.world_from_object * vec4(position, 1.0)).xyz;
  world_normal = mat3(object.world_from_object) * normal;  // uniform scale assumed for a preview
  out_uv = uv;
}
