#version 450
// y = a·x + b·y per colour channel: the vector updates of conjugate gradients.
layout(local_size_x = 256) in;

layout(std430, binding = 0) readonly buffer X { vec4 x[]; };
layout(std430, binding = 1) buffer Y { vec4 y[]; };
layout(push_constant) uniform Params {
  vec4 a;
  vec4 b;
  uint count;
  uint group_offset;
} params;

void main() {
  const uint i = (params.group_offset + gl_WorkGroupID.x) * gl_WorkGroupSize.x + gl_LocalInvocationID.x;
  if (i < params.count) y[i] = params.a * x[i] + params.b * y[i];
}
