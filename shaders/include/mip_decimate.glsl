// mip_decimate.comp's interface, mirrored by player/texture_builder.cpp (DecimateParams, with
// static_asserts on its layout; kGroupSize through the generated shaders/constants.h).

const uint kGroupSize = 16;  // local size in x and y

layout(push_constant) uniform Params {
  uint fine_offset, fine_width, fine_used_w, fine_used_h;
  uint coarse_offset, coarse_width, coarse_height, used_w, used_h;
} params;
