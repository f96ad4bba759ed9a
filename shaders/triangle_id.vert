#version 450
// Whole-scene raster of triangle identifiers for chart visibility (thesis 3.2): positions only,
// with the object's first scene-wide triangle number passed on to the fragment stage.
#extension GL_GOOGLE_include_directive : require
#include "triangle_id.glsl"
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;  // SceneGeometry's layout; unused here
layout(location = 2) in vec2 uv;

void main() { gl_Position = object.clip_from_object * vec4(position, 1.0); }
