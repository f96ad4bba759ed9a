// capture_compact.comp's interface, mirrored by engine/infer/texel_id_capture.cpp
// (CompactParams, with static_asserts on its layout; kGroupSize through the generated
// shaders/constants.h).

const uint kGroupSize = 8;  // local size in x and y

// width: the whole target's (pixel indices are y·width + x); (x0, y0, w, h): the rectangle to scan;
// capacity: the entries the entry buffer holds (the count keeps growing past it, so the host sees
// an overflow); encoding: how the channels report (ProbeEncoding); pass: the pass's index in its
// submission, the fourth component of each entry.
const uint kEncodingSplit = 0;      // R weighs the one probe G and B name (16-bit halves), A checks
const uint kEncodingClustered = 1;  // R, G, B weigh the probes id, id + 1, id + 2 of the cell A names
const uint kEncodingPaired = 2;     // R, B weigh the two probes of the cell G names, A checks
layout(push_constant) uniform Params {
  uint width;
  uint x0;
  uint y0;
  uint w;
  uint h;
  uint capacity;
  uint encoding;
  uint pass;
} params;
