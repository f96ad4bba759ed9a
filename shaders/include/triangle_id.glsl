// The object block that triangle_id.vert and triangle_id.frag share, mirrored by
// engine/infer/visibility.cpp (TriangleIdPush, with static_asserts on its layout).

layout(push_constant) uniform Object {
  mat4 clip_from_object;
  uint first_triangle;  // scene-wide number of the object's triangle 0
} object;
