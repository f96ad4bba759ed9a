#pragma once
// MIP levels of a chart texture whose used region (texels [0, used) from the top-left corner) is
// smaller than its power-of-two size (thesis 3.2): a 2×2 box filter in which a level of odd used
// size is first extended by replicating its last used row or column, so no texel outside the used
// region — undefined, never solved or stored — filters into a coarser level. The CPU counterpart
// of the player's mip_decimate.comp, beside the object raster so the reference raster and the
// encoder reach it without inference.

#include <cstdint>
#include <vector>

#include "engine/image/image.h"

namespace rayfold::gpu {

// The used extent of `level` for a used extent `used` of level 0: ⌈used / 2^level⌉, at least 1.
uint32_t used_mip_size(uint32_t used, uint32_t level);

// The full chain of a power-of-two level 0 (full_mip_count levels, mip_size sizes).
// Texels outside each level's used region are filled by replicating its border, so a sampler
// that reaches past the used region reads the edge value rather than whatever lay there.
std::vector<Image> build_used_region_mips(const Image& level0, uint32_t used_width, uint32_t used_height);

}  // namespace rayfold::gpu
