// display_filter.comp's interface, mirrored by player/frame_renderer.cpp (DisplayFilterParams,
// with static_asserts on its layout; kGroupSize through the generated shaders/constants.h).

const uint kGroupSize = 16;  // local size in x and y

layout(push_constant) uniform Params {
  uint width, height;   // display pixels
  int supersampling;
  int first, size;      // the footprint starts at X·s + first and is size × size taps
  float inverse_gamma;
} params;
