// texture_compose.comp's interface, mirrored by player/texture_builder.cpp (ComposeParams, with
// static_asserts on its layout; kLevels and kGroupSize through the generated shaders/constants.h).

// Level images per layer the pass reads directly: bindings [0, kLevels) the diffuse layer's,
// [kLevels, 2·kLevels) the specular layer's, 2·kLevels the chain. A define, so that
// texture_compose.comp can check its spelled-out binding list against it.
#define kLevels 8
const uint kGroupSize = 16;  // local size in x and y

layout(push_constant) uniform Params {
  uint width, height, used_width, used_height;
  float gamma, weight;
  uint diffuse_levels, specular_levels;  // 0 … kLevels
  uint accumulate;                       // add onto the chain's level 0 instead of writing it
} params;
