// dct_inverse.comp's interface, mirrored by player/level_decoder.cpp (InverseDctParams, with
// static_asserts on its layout; kBlockSize through the generated shaders/constants.h).

// The DCT block side (dct_codec.h codes 8×8 blocks): one workgroup per block, one invocation
// per texel.
const uint kBlockSize = 8;

layout(push_constant) uniform Params {
  uint width, height, blocks_x;
  uint coefficient_offset, steps_offset;
} params;
