#pragma once
// From the supersampled capture to display pixels
// (docs/design.md, "Gold rendering and segmentation" and "Rendering matrix and capture"): rows
// of A captured at s× resolution are combined with the segmentation's Gaussian and divided by
// the object's filtered coverage, so A predicts exactly what segmentation makes of a gold layer,
// G∗(mask·L) / G∗(mask). Pixels the object covers too little are no constraints.

#include <vector>

#include "engine/image/image.h"
#include "engine/image/pixel_filter.h"
#include "engine/infer/rendering_matrix.h"

namespace rayfold {

struct DisplayFilterSettings {
  int supersampling = 2;            // capture resolution / display resolution, per axis
  float coverage_threshold = 0.5f;  // rows whose filtered coverage is below this are dropped
};

// `coverage`, if given, receives the filtered coverage of every display pixel (row-major).
RenderingMatrix filter_to_display(const RenderingMatrix& supersampled, const PixelFilter& filter,
                                  const DisplayFilterSettings& settings, std::vector<float>* coverage = nullptr);

// The image counterpart, for rendered pictures, is filter_image_to_display (pixel_filter.h):
// the reference raster uses it without inference.

// Segmentation of one gold layer: layer / coverage where coverage ≥ threshold; alpha = 1 there
// and 0 elsewhere (not a constraint).
Image segment_layer(const Image& layer, const Image& coverage, float threshold);

}  // namespace rayfold
