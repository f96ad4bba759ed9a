#pragma once
// Image error metrics over R, G and B (alpha is coverage, not colour), accumulated in double.

#include "engine/image/image.h"

namespace rayfold {

// Mean of the squared difference over every pixel and the three colour channels.
double mse(const Image& a, const Image& b);

// Each pixel weighs weights.at(x, y).a (a coverage mask), so partially covered edge pixels
// count in proportion: sum(w·e) / (3·sum(w)).
double weighted_mse(const Image& a, const Image& b, const Image& weights);

// Only pixels with coverage.at(x, y).a >= coverage_threshold count, each equally; this is how
// segmentation decides which pixels constrain an object
// (docs/design.md, "Gold rendering and segmentation").
double masked_mse(const Image& a, const Image& b, const Image& coverage, float coverage_threshold);

// 10·log10(peak² / mse); +infinity for identical images (mse == 0). The one PSNR every
// figure uses, so figures of one kind compare across programs.
double psnr_db(double mse, double peak = 1.0);
// The same of a squared error summed over `values` values, 10·log10(peak²·values / squared_error):
// pooled figures divide once, as they always have, so their bits stay those of earlier reports.
double pooled_psnr_db(double squared_error, double values, double peak = 1.0);
double psnr_db(const Image& a, const Image& b, double peak = 1.0);

}  // namespace rayfold
