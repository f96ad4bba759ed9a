#pragma once
// The forward-mapping baseline (docs/design.md, "Baselines"): each texel takes the segmented
// image's value around the screen position it lands on, filtered with a Lanczos kernel; texels no
// pixel sees are filled from their neighbours (pull-push), coarser MIP levels by box filtering.
// Where a texel lands is read off a bilinear rendering matrix — the weighted centroid of the
// pixels it contributes to — so visibility and projection are exactly the rasterizer's.

#include <span>
#include <vector>

#include <glm/vec4.hpp>

#include "engine/image/image.h"
#include "engine/infer/rendering_matrix.h"

namespace rayfold {

struct ForwardMappingSettings {
  int lanczos_lobes = 2;
};

// `bilinear` is the object's level-0 rendering matrix at display resolution; `segmented` the
// layer to map (alpha 1 marks valid pixels). Returns texels in `layout` order (every level).
std::vector<glm::vec4> forward_map(const RenderingMatrix& bilinear, const Image& segmented, const TexelLayout& layout,
                                   const ForwardMappingSettings& settings = {});

// One view-independent texture from several views (a diffuse layer's viewpoints): each texel
// averages what every view maps to it, weighted by how much of that view it feeds (its summed
// bilinear weight), so a view that sees the texel at a grazing angle counts for little.
struct ForwardView {
  const RenderingMatrix* bilinear = nullptr;
  const Image* segmented = nullptr;
};
std::vector<glm::vec4> forward_map(std::span<const ForwardView> views, const TexelLayout& layout,
                                   const ForwardMappingSettings& settings = {});

// Fills undefined level-0 texels (alpha 0) by pull-push, then builds the coarser levels of
// `layout` by 2×2 box filtering: the MIP chain every baseline and test texture shares.
void fill_and_build_mips(std::vector<glm::vec4>& texels, const TexelLayout& layout);

}  // namespace rayfold
