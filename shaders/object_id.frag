#version 450
// Writes the object's id (object index + 1) to an R32_UINT target, so 0 stays "no object": the
// silhouettes that imported masks and segmentation are checked against. The id comes from a
// uniform buffer because scene_preview.vert's matrices already fill the 128 bytes of push
// constants a device must offer.
layout(location = 0) in vec3 world_position;  // scene_preview.vert's outputs, unused here
layout(location = 1) in vec3 world_normal;
layout(location = 2) in vec2 uv;

layout(std140, binding = 0) uniform Object {
  uvec4 id;  // x
} object;

layout(location = 0) out uint id;

void main() { id = object.id.x; }
