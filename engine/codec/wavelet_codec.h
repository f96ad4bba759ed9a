#pragma once
// The wavelet level codec (docs/design.md, "Texture compression"): JPEG 2000 through OpenJPEG, in memory.
//
// The float RGB values are mapped to 16-bit signed integers with one scale for all three channels,
// S = 32767 / max|v| (S = 1 for an all-zero image; at most 2^20), so that the codec's
// own MSE-driven rate allocation is also MSE-driven in signal units. The codestream is a raw J2K
// codestream: one tile, irreversible 9/7 wavelet, the irreversible colour transform, one quality
// layer, up to 6 resolutions (fewer for small images: at most ⌊log₂ min(w, h)⌋ + 1).
//
// Rate control is OpenJPEG's fixed-quality mode: the layer's target PSNR in signal units (peak 1)
// is P = 3.01·quality − 13.3 dB (the DCT codec's high-rate PSNR at the same quality), given to
// OpenJPEG as P + 20·log10((2^16 − 1)/S), its PSNR relative to the 16-bit peak.
//
// Stream (after the level header of level_codec.h):
//   f32   scale S (little-endian; finite, positive)
//   bytes the J2K codestream to the end of the stream

#include <cstdint>
#include <span>
#include <vector>

#include "engine/codec/level_image.h"

namespace rayfold::codec {

double wavelet_target_psnr(double quality);
std::vector<uint8_t> encode_wavelet(const LevelImage& image, double quality);
// The whole level stream (header included); throws bad_input for anything malformed.
LevelImage decode_wavelet(std::span<const uint8_t> stream);

}  // namespace rayfold::codec
