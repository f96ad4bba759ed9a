#version 450
// Whole-scene raster of triangle identifiers for chart visibility (thesis 3.2): positions only,
// with the object's first scene-wide triangle number passed on to the fragment stage.
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;  // SceneGeometry's layout; unused here
layout(location = 2) in vec2 uv;

layout(push_constant) uniform Object {
  mat4 clip_from_object;
  uint first_triangle;  // scene-wide number of the object's triangle 0
} object;

void main() { gl_Position = object.clip_from_object * vec4(position, 1.0); }
