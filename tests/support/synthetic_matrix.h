#pragma once
// Rendering matrices built in code, shaped like the sampler's: every row is the bilinear or
// trilinear filter weights of one sample of a texture with a full MIP chain (texel centres at
// (i + ½)/size, clamp-to-edge), for the solver's tests and its benchmark.

#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/infer/rendering_matrix.h"

namespace rayfold::test {

// Appends the row of a sample at normalized (u, v) and level of detail lod ≥ 0: bilinear on
// level ⌊lod⌋ and ⌊lod⌋+1 mixed by the fraction (trilinear); an integral lod is bilinear.
void append_sample_row(RenderingMatrix& a, float u, float v, float lod);

// An empty matrix over a width×height texture with a full chain; rows index a 1-row image
// whose width grows with them.
RenderingMatrix empty_matrix(uint32_t width, uint32_t height);

// rows samples at uniform random (u, v) in [0, u_max)×[0,1) and lod in [lod_min, lod_max].
RenderingMatrix random_samples(uint32_t size, uint32_t rows, float lod_min, float lod_max, uint32_t seed,
                               float u_max = 1.0f);

// per_texel samples near the centre of every texel of every level (jittered by up to 0.3 texel,
// lod raised by up to 0.3): each row is dominated by one texel, so A is well conditioned.
RenderingMatrix texel_centre_samples(uint32_t size, uint32_t per_texel, uint32_t seed);

// A floor-like view of image_width×image_height pixels: u across, v down the image, the level
// of detail growing from lod_near to lod_far towards the top, so neighbouring pixels read
// neighbouring texels as a real rendering does.
RenderingMatrix floor_view(uint32_t size, uint32_t image_width, uint32_t image_height, float lod_near, float lod_far);

// b = A·x per channel, in double.
std::vector<glm::vec3> render(const RenderingMatrix& a, std::span<const glm::vec3> x);

std::vector<glm::vec3> random_texture(uint32_t texels, float low, float high, uint32_t seed);

}  // namespace rayfold::test
