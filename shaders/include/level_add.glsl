// level_add.comp's interface, mirrored by player/texture_builder.cpp (AddParams, with
// static_asserts on its layout; kGroupSize through the generated shaders/constants.h).

const uint kGroupSize = 256;  // local size in x

layout(push_constant) uniform Params { uint count; uint first; } params;
