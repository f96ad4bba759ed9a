#version 450
// One MIP level of an environment map from its cube atlas (engine/codec/cube_atlas.h), which the
// pyramid's level images were added into: the level's residual plus the 2 × 2 average of the
// level above, decoded in place by the previous dispatch, written back in place; then raised from
// the coded gamma domain (odd-symmetric) to linear into the cube chain, whose level is its six
// faces in order, each row-major, as the cube image's layers are copied. With --blend several
// samples' maps are accumulated with their weights.
#extension GL_GOOGLE_include_directive : require
#include "cube_compose.glsl"

layout(local_size_x = kGroupSize, local_size_y = kGroupSize) in;
layout(std430, binding = 0) buffer Atlas { float v[]; } atlas;
layout(std430, binding = 1) buffer Chain { vec4 texels[]; } chain;

uint atlas_width() { return (params.coverage != 0u ? 4u : 2u) * params.face_size; }

// The coded value at texel (x, y) of level l: RGB at the level's place, coverage in channel 0 of
// the chain beside it.
vec4 coded(uint l, uint x, uint y) {
  uint x0 = 2u * params.face_size - 2u * (params.face_size >> l);
  uint i = (y * atlas_width() + x0 + x) * 3u;
  vec4 g = vec4(atlas.v[i], atlas.v[i + 1u], atlas.v[i + 2u], 0.0);
  if (params.coverage != 0u) g.a = atlas.v[(y * atlas_width() + 2u * params.face_size + x0 + x) * 3u];
  return g;
}

void store(uint l, uint x, uint y, vec4 g) {
  uint x0 = 2u * params.face_size - 2u * (params.face_size >> l);
  uint i = (y * atlas_width() + x0 + x) * 3u;
  atlas.v[i] = g.r;
  atlas.v[i + 1u] = g.g;
  atlas.v[i + 2u] = g.b;
  if (params.coverage != 0u) atlas.v[(y * atlas_width() + 2u * params.face_size + x0 + x) * 3u] = g.a;
}

// map_decode of engine/codec/cube_atlas.h: |g|^γ up to 1, exp(γ(|g| − 1)) beyond, with g's sign.
vec4 decode(vec4 g) {
  vec4 a = abs(g);
  return sign(g) * mix(pow(a, vec4(params.gamma)), exp(params.gamma * (a - 1.0)), greaterThan(a, vec4(1.0)));
}

void main() {
  uint n = params.face_size >> params.level;
  uint x = gl_GlobalInvocationID.x, y = gl_GlobalInvocationID.y;
  if (x >= n || y >= 6u * n) return;
  vec4 g = coded(params.level, x, y);
  if (params.level > 0u) {
    uint l = params.level - 1u;
    g += 0.25 * (coded(l, 2u * x, 2u * y) + coded(l, 2u * x + 1u, 2u * y) + coded(l, 2u * x, 2u * y + 1u) +
                 coded(l, 2u * x + 1u, 2u * y + 1u));
  }
  store(params.level, x, y, g);
  vec4 linear = decode(g);
  if (params.coverage == 0u) linear.a = 1.0;
  uint i = params.chain_offset + y * n + x;
  chain.texels[i] = params.accumulate != 0u ? chain.texels[i] + params.weight * linear : params.weight * linear;
}
