#pragma once
// The conformance check of each capture test (docs/design.md, "Rendering matrix and capture"): a captured A's rows are
// convex combinations, and rendering a fresh random texture through the real pipeline gives A·x,
// with no lit pixel that is not a row.

#include <cstdint>
#include <span>

#include "engine/infer/texel_id_capture.h"

namespace rayfold::test {

struct CaptureCheck {
  double worst_weight_sum_error = 0;  // max over rows of |Σ weights − 1|
  float smallest_weight = 0;          // min over entries
  double worst_abs_error = 0;         // max over rows and channels of |render − A·x|
  int stray_pixels = 0;               // lit pixels of the render that are not rows of A
  uint32_t seed = 0;                  // of the random texture, for reproduction
};

// The random texture's seed: kDefaultCaptureSeed, so that runs are reproducible, unless
// RAYFOLD_CAPTURE_SEED says otherwise: "random" for a fresh one from std::random_device each run
// (to look for a failing texture), a number to reproduce one. The seed is printed either way.
inline constexpr uint32_t kDefaultCaptureSeed = 20260101;
uint32_t capture_texture_seed();

// How far a picture rendered with texels x is from A·x on A's rows (the largest difference over
// rows and RGBA channels), and how many of its lit pixels are no row of A.
struct RenderAgreement {
  double worst_abs_error = 0;
  int stray_pixels = 0;
};
RenderAgreement compare_render(const RenderingMatrix& A, std::span<const glm::vec4> x, const Image& rendered);

CaptureCheck check_capture(TexelIdCapture& capture, const Scene& scene, const CaptureRequest& request,
                           const RenderingMatrix& A);

// check_capture with the suite's tolerances: weights > 0 summing to 1 within 1e-5, the render
// equal to A·x within 1e-4 absolute (both sides use the sampler's same weights, so what is left
// is float rounding), no stray pixel. Records max_abs_error and prints the seed.
void expect_conformant_capture(TexelIdCapture& capture, const Scene& scene, const CaptureRequest& request,
                               const RenderingMatrix& A);

// Two captures of one object by different schemes: the same pixels, columns and weights bit for
// bit (each weight is the sampler's for that texel, whichever pass found it).
void expect_same_rows(const RenderingMatrix& a, const RenderingMatrix& b);

}  // namespace rayfold::test
