// capture_compact.comp's interface, mirrored by engine/infer/texel_id_capture.cpp
// (CompactParams, with static_asserts on its layout; kGroupSize through the generated
// shaders/constants.h).

const uint kGroupSize = 8;  // local size in x and y

// width: the whole target's (pixel indices are y·width + x); (x0, y0, w, h): the rectangle to scan;
// capacity: the entries the entry buffer holds (the count keeps growing past it, so the host sees
// an overflow); clustered: 1 where R, G, B weigh the probes id, id + 1, id + 2 of the cell A names,
// 0 where R weighs the one probe G and B name (split in 16-bit halves) and A checks.
layout(push_constant) uniform Params {
  uint width;
  uint x0;
  uint y0;
  uint w;
  uint h;
  uint capacity;
  uint clustered;
} params;
