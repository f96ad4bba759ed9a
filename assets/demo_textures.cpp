#include "assets/demo_textures.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <stb_image_write.h>
#include <glm/common.hpp>
#include <glm/exponential.hpp>
#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "engine/core/error.h"

namespace rayfold::demo {
namespace {

using glm::vec2;
using glm::vec3;

// A stateless integer hash (Chris Wellons' lowbias32): noise depends only on the lattice
// point, never on evaluation order, which keeps every run of the generator bit-identical.
uint32_t hash(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

float lattice_value(int i, int j, uint32_t seed) {
  const uint32_t h = hash(uint32_t(i) * 0x9e3779b1U ^ hash(uint32_t(j) + seed));
  return float(h >> 8) * (1.0f / 16777216.0f);
}

// Value noise in [0,1) with a C¹ (smoothstep) blend between lattice values.
float value_noise(vec2 p, uint32_t seed) {
  const vec2 cell = glm::floor(p);
  const vec2 f = p - cell;
  const vec2 w = f * f * (3.0f - 2.0f * f);
  const int i = int(cell.x), j = int(cell.y);
  const float a = lattice_value(i, j, seed), b = lattice_value(i + 1, j, seed);
  const float c = lattice_value(i, j + 1, seed), d = lattice_value(i + 1, j + 1, seed);
  return glm::mix(glm::mix(a, b, w.x), glm::mix(c, d, w.x), w.y);
}

// Fractal sum of octaves, normalised back to [0,1).
float fbm(vec2 p, int octaves, uint32_t seed) {
  float sum = 0.0f, amplitude = 0.5f, norm = 0.0f;
  for (int o = 0; o < octaves; ++o) {
    sum += amplitude * value_noise(p, seed + uint32_t(o) * 1013U);
    norm += amplitude;
    amplitude *= 0.5f;
    p = 2.03f * p + vec2(17.1f, 5.3f);
  }
  return sum / norm;
}

float smoothstep(float e0, float e1, float x) {
  const float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
  return t * t * (3.0f - 2.0f * t);
}

uint8_t encode_srgb(float linear) {
  const float c = std::clamp(linear, 0.0f, 1.0f);
  const float s = c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
  return uint8_t(std::lround(s * 255.0f));
}

// Fills an image by averaging `pattern` (linear RGB of a point in texture space, u right and
// v down) over a 4×4 grid inside each texel: a box-filtered texture has no aliased edges.
template <typename Pattern>
Rgb8Image rasterize(int width, int height, Pattern&& pattern) {
  Rgb8Image image{width, height, std::vector<uint8_t>(size_t(width) * size_t(height) * 3)};
  constexpr int kGrid = 4;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      vec3 sum{0.0f};
      for (int sy = 0; sy < kGrid; ++sy) {
        for (int sx = 0; sx < kGrid; ++sx) {
          const vec2 uv{(float(x) + (float(sx) + 0.5f) / kGrid) / float(width),
                        (float(y) + (float(sy) + 0.5f) / kGrid) / float(height)};
          sum += pattern(uv);
        }
      }
      const vec3 c = sum / float(kGrid * kGrid);
      uint8_t* px = &image.pixels[(size_t(y) * size_t(width) + size_t(x)) * 3];
      px[0] = encode_srgb(c.r);
      px[1] = encode_srgb(c.g);
      px[2] = encode_srgb(c.b);
    }
  }
  return image;
}

}  // namespace

Rgb8Image make_floor_texture(int size, vec2 extent, float tile_size) {
  const vec3 pale{0.62f, 0.58f, 0.51f}, vein{0.36f, 0.33f, 0.30f};
  const vec3 slate{0.075f, 0.080f, 0.095f}, grout{0.22f, 0.21f, 0.19f};
  const float grout_half_width = 0.004f;
  return rasterize(size, size, [&](vec2 uv) {
    const vec2 p = uv * extent;  // metres across the floor
    const vec2 cell = glm::floor(p / tile_size);
    const vec2 local = p - cell * tile_size;
    const float edge = std::min(std::min(local.x, tile_size - local.x), std::min(local.y, tile_size - local.y));
    if (edge < grout_half_width) return grout;
    // Each tile is cut from a different part of the stone, and no two are quite the same shade.
    const int i = int(cell.x), j = int(cell.y);
    const float tint = 0.92f + 0.16f * lattice_value(i, j, 7u);
    const vec2 offset = 37.0f * vec2(lattice_value(i, j, 11u), lattice_value(i, j, 13u));
    if (((i + j) & 1) == 0) {
      // Marble: thin veins where a warped diagonal wave crosses zero.
      const float warp = 5.0f * fbm(1.6f * (p + offset), 4, 21u);
      const float wave = std::abs(std::sin(3.0f * (p.x + 0.6f * p.y) + warp));
      const float veins = 1.0f - smoothstep(0.0f, 0.12f, wave);
      const float cloud = 0.9f + 0.2f * fbm(4.0f * (p + offset), 3, 23u);
      return tint * glm::mix(cloud * pale, vein, 0.7f * veins);
    }
    const float mottle = 0.85f + 0.3f * fbm(6.0f * (p + offset), 3, 29u);
    return tint * mottle * slate;
  });
}

Rgb8Image make_wallpaper_texture(int width, int height, float length, float wall_height) {
  const vec3 cream{0.72f, 0.62f, 0.42f}, sage{0.26f, 0.36f, 0.28f}, gold{0.52f, 0.36f, 0.12f};
  const vec3 petal{0.42f, 0.06f, 0.05f}, paint{0.74f, 0.72f, 0.68f}, groove{0.40f, 0.39f, 0.37f};
  // A whole number of stripes round the room, so the pattern also closes at the strip's seam.
  const float period = length / std::round(length / 0.4f);
  const float wide = 0.65f * period, pin = 0.01f;  // stripe widths in metres
  const float motif_rows = 0.30f, motif_radius = 0.045f;
  const float skirting = 0.12f;
  return rasterize(width, height, [&](vec2 uv) {
    const float s = uv.x * length;                // metres along the strip of walls
    const float y = (1.0f - uv.y) * wall_height;  // metres above the floor
    if (y < skirting) {
      // A painted skirting board with a groove near its top edge.
      return (y > skirting - 0.012f && y < skirting - 0.006f) ? groove : paint;
    }
    const float stripe = std::floor(s / period);
    const float x = s - stripe * period;
    const float paper = 0.96f + 0.08f * fbm(vec2(4.0f * s, 4.0f * y), 2, 31u);
    if (x >= wide && x < wide + pin) return paper * gold;
    if (x >= period - pin) return paper * gold;
    if (x >= wide) return paper * sage;
    // Alternate wide stripes stagger their flowers by half a row.
    const float row_offset = (int(stripe) & 1) ? 0.5f * motif_rows : 0.0f;
    const float row = std::floor((y - skirting - row_offset) / motif_rows);
    const vec2 d{x - 0.5f * wide, y - (skirting + row_offset + (row + 0.5f) * motif_rows)};
    const float r = glm::length(d), theta = std::atan2(d.y, d.x);
    if (r < 0.012f) return gold;
    if (r < motif_radius * (0.45f + 0.55f * std::abs(std::cos(2.0f * theta)))) return petal;
    return paper * cream;
  });
}

Rgb8Image make_wood_texture(int size) {
  const vec3 early{0.50f, 0.30f, 0.15f}, late{0.24f, 0.12f, 0.05f};
  return rasterize(size, size, [&](vec2 uv) {
    // A flat-sawn board: the growth rings are cylinders about a log axis that runs along u a
    // little beneath the surface and wanders, so the cut shows them as stripes that open into
    // arches where the axis comes closest.
    const float axis = 0.5f + 0.2f * (uv.x - 0.5f) + 0.25f * (fbm(vec2(1.3f * uv.x, 0.7f), 3, 37u) - 0.5f);
    const float across = 0.6f * (uv.y - axis);
    const float depth = 0.025f + 0.03f * fbm(vec2(2.0f * uv.x, 3.0f * uv.y), 2, 39u);
    const float warp = 0.8f * fbm(vec2(3.0f * uv.x, 12.0f * uv.y), 4, 41u);
    const float rings = 110.0f * std::sqrt(across * across + depth * depth) + warp;
    const float phase = rings - std::floor(rings);
    const float latewood = smoothstep(0.55f, 0.95f, phase) * (1.0f - smoothstep(0.95f, 1.0f, phase));
    const float fibre = 0.88f + 0.24f * value_noise(vec2(5.0f * uv.x, 220.0f * uv.y), 43u);
    const float tone = 0.9f + 0.2f * fbm(vec2(1.5f * uv.x, 4.0f * uv.y), 2, 47u);
    return tone * fibre * glm::mix(early, late, 0.75f * latewood);
  });
}

std::vector<uint8_t> encode_png(const Rgb8Image& image) {
  std::vector<uint8_t> png;
  auto append = [](void* context, void* data, int size) {
    auto* out = static_cast<std::vector<uint8_t>*>(context);
    const auto* bytes = static_cast<const uint8_t*>(data);
    out->insert(out->end(), bytes, bytes + size);
  };
  if (!stbi_write_png_to_func(append, &png, image.width, image.height, 3, image.pixels.data(), image.width * 3)) {
    throw internal_error("PNG encoding of a {}×{} texture failed", image.width, image.height);
  }
  return png;
}

}  // namespace rayfold::demo
