// cube_compose.comp's interface, mirrored by player/environment_builder.cpp (ComposeParams, with
// static_asserts on its layout; kGroupSize through the generated shaders/constants.h).

const uint kGroupSize = 16;  // local size in x and y

layout(push_constant) uniform Params {
  uint face_size;    // level 0's
  uint level;        // the level this dispatch decodes; level − 1 is decoded already
  uint coverage;     // 1: a local map, whose coverage chain follows in channel 0
  uint chain_offset; // the level's first texel in the chain
  float gamma, weight;
  uint accumulate;   // add onto the chain instead of writing it
} params;
