#version 450
// y[i] = a * x[i] + b: the smallest compute pass, used to check device round trips.
layout(local_size_x = 256) in;
layout(std430, binding = 0) readonly buffer Input { float x[]; };
layout(std430, binding = 1) writeonly buffer Output { float y[]; };
layout(push_constant) uniform Params { uint count; float a; float b; } params;

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i < params.count) y[i] = params.a * x[i] + params.b;
}
