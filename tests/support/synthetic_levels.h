#pragma once
// Synthetic level images for the codec tests and benchmark: what a pyramid's top level and its
// detail levels look like, without a compile behind them.

#include <cstdint>

#include "engine/codec/level_image.h"

namespace rayfold::codec::test {

// A top-level-like image: sums of sines in [0, 1] with a few hard edges and a little noise.
LevelImage smooth_textured(uint32_t w, uint32_t h, uint32_t seed = 1);
// A Laplacian-detail-like image: signed, mostly near zero, sparse larger values along edges.
LevelImage signed_residual(uint32_t w, uint32_t h, uint32_t seed = 2);

}  // namespace rayfold::codec::test
