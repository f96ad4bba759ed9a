#version 450
// Dequantization, 8×8 inverse DCT and YCoCg → RGB of one DCT-coded level image: the GPU half
// of the decoder, mirroring codec::dequantize_inverse_dct (dct_codec.h states the layout). One
// workgroup per 8×8 block, one invocation per texel; the transform is separable, rows first.
#extension GL_GOOGLE_include_directive : require
#include "dct_inverse.glsl"
layout(local_size_x = kBlockSize, local_size_y = kBlockSize) in;

// Quantized coefficients (int32, block-major, then channel, then v·8 + u) and, at
// steps_offset, the 3·64 quantizer steps as float bits.
layout(std430, binding = 0) readonly buffer Coefficients { int data[]; } coefficients;
layout(std430, binding = 1) writeonly buffer Texels { float rgb[]; } texels;

shared float F[3][64];    // dequantized coefficients
shared float rows[3][64]; // after the horizontal pass: rows[c][v·8 + i]

const float kPi = 3.14159265358979;

// a(k)·cos((2x+1)kπ/16): the orthonormal DCT-II basis.
float basis(uint k, uint x) { return (k == 0 ? sqrt(0.125) : 0.5) * cos(float((2 * x + 1) * k) * kPi / 16.0); }

void main() {
  const uint bx = gl_WorkGroupID.x, by = gl_WorkGroupID.y;
  const uint i = gl_LocalInvocationID.x, j = gl_LocalInvocationID.y, k = j * 8 + i;
  const uint block = params.coefficient_offset + (by * params.blocks_x + bx) * 3 * 64;
  for (uint c = 0; c < 3; ++c)
    F[c][k] = float(coefficients.data[block + c * 64 + k]) * intBitsToFloat(coefficients.data[params.steps_offset + c * 64 + k]);
  barrier();
  // Horizontal: invocation (i, j) makes row v = j at column i.
  for (uint c = 0; c < 3; ++c) {
    float s = 0.0;
    for (uint u = 0; u < 8; ++u) s += basis(u, i) * F[c][j * 8 + u];
    rows[c][j * 8 + i] = s;
  }
  barrier();
  float f[3];
  for (uint c = 0; c < 3; ++c) {
    float s = 0.0;
    for (uint v = 0; v < 8; ++v) s += basis(v, j) * rows[c][v * 8 + i];
    f[c] = s;
  }
  const uint x = bx * 8 + i, y = by * 8 + j;
  if (x >= params.width || y >= params.height) return;
  const float t = f[0] - f[2];
  const uint o = (y * params.width + x) * 3;
  texels.rgb[o + 0] = t + f[1];
  texels.rgb[o + 1] = f[0] + f[2];
  texels.rgb[o + 2] = t - f[1];
}
