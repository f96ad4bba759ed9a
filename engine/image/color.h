#pragma once
// Transfer functions between linear radiance and the encoded values that 8-bit images and
// quantized textures store. Image overloads transform R, G and B; alpha is coverage, never
// encoded.

#include "engine/image/image.h"

namespace rayfold {

// IEC 61966-2-1 sRGB, piecewise: a linear toe below 0.0031308 (0.04045 encoded), a 1/2.4 power
// above. Values outside [0, 1] follow the same pieces (negatives stay on the linear toe), so
// HDR values survive a round trip; clamping is the quantizer's job.
float srgb_to_linear(float encoded);
float linear_to_srgb(float linear);

// Pure power-law coding, x^(1/gamma) and x^gamma. Gamma-compensated texture coding (thesis 4.6)
// quantizes encoded values so that error is spread evenly in perceived rather than linear
// brightness. Odd-symmetric (sign(x)·|x|^p) because solved texel values may be slightly
// negative, and the pair must invert exactly.
float gamma_encode(float linear, float gamma);
float gamma_decode(float encoded, float gamma);

Image srgb_to_linear(Image encoded);
Image linear_to_srgb(Image linear);
Image gamma_encode(Image linear, float gamma);
Image gamma_decode(Image encoded, float gamma);

}  // namespace rayfold
