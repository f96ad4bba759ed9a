#pragma once
// The coded form of one cube map with its whole MIP chain (docs/design.md, "Environment maps"):
// one level image, so a reflector's maps over parameter space go through the same Laplacian
// pyramid, 2D codecs and storage allocation as textures. Level l (faces s_l = s >> l wide,
// stacked top to bottom as CubeMapExr keeps them: s_l × 6·s_l) sits at x = 2s − 2·s_l, left of
// the next; so the RGB chain is 2s × 6s. A local map's coverage chain follows at x = 2s in
// channel 0 (the other two stay zero, which codes to almost nothing).
//
// Values are coded in map_encode's domain, odd-symmetric (maps are signed: least squares rings
// around a lamp), and every level but 0 is stored as its residual from the 2 × 2 average of the level above it
// (decoders add it to their decoded level): inferred MIP levels are unknowns of their own, yet
// mostly what decimation predicts.

#include <cstdint>
#include <span>
#include <vector>

#include "engine/codec/level_image.h"
#include "engine/image/image.h"

namespace rayfold::codec {

// The maps' coded domain: x^(1/γ) up to 1 as textures have it, then 1 + ln(x)/γ, continuous
// with its slope; odd-symmetric. A lamp of radiance 250 codes to 3.5 instead of 12.3, so the
// storage allocation, which measures squared error in the coded domain, weighs a highlight's
// error by its relative size, as a display that saturates there shows it, rather than letting the
// few brightest texels take a reflector's bytes.
float map_encode(float linear, float gamma);
float map_decode(float coded, float gamma);

uint32_t cube_level_count(uint32_t face_size);  // face_size down to 1: log2(face_size) + 1
uint32_t cube_atlas_width(uint32_t face_size, bool coverage);
uint32_t cube_atlas_height(uint32_t face_size);
uint32_t cube_atlas_level_x(uint32_t face_size, uint32_t level);

// `levels[l]`: s_l × 6·s_l linear RGBA (alpha read only with `coverage`), every level of the
// chain. Throws an internal error for a chain that is not a cube's.
LevelImage cube_atlas(std::span<const Image> levels, bool coverage, float gamma);
// The inverse: the linear chain (alpha 1 without `coverage`).
std::vector<Image> cube_levels(const LevelImage& atlas, uint32_t face_size, bool coverage, float gamma);

}  // namespace rayfold::codec
