// scale_add.comp's interface, mirrored by tests/gpu/context_test.cpp (ScaleAddParams, with
// static_asserts on its layout; kGroupSize through the generated shaders/constants.h).

const uint kGroupSize = 256;  // local size in x

layout(push_constant) uniform Params { uint count; float a; float b; } params;
