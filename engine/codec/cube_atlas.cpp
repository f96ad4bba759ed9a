#include "engine/codec/cube_atlas.h"

#include <bit>
#include <cmath>

#include "engine/core/error.h"

namespace rayfold::codec {
namespace {

constexpr uint32_t kFaces = 6;

// The 2 × 2 average of level `coarse − 1` at texel (x, y) of level `coarse`, reading channel c
// of the chain's coded values through `at(level, x, y, c)`. Faces are stacked at even rows, so
// the four texels lie on one face.
template <class At>
float decimated(const At& at, uint32_t coarse, uint32_t x, uint32_t y, int c) {
  return 0.25f * (at(coarse - 1, 2 * x, 2 * y, c) + at(coarse - 1, 2 * x + 1, 2 * y, c) +
                  at(coarse - 1, 2 * x, 2 * y + 1, c) + at(coarse - 1, 2 * x + 1, 2 * y + 1, c));
}

void check_face_size(uint32_t face_size) {
  if (face_size == 0 || !std::has_single_bit(face_size))
    throw internal_error("cube atlas of faces {} texels wide (not a power of two)", face_size);
}

}  // namespace

float map_encode(float linear, float gamma) {
  const double x = std::abs(double(linear));
  const double g = x <= 1.0 ? std::pow(x, 1.0 / gamma) : 1.0 + std::log(x) / gamma;
  return float(std::copysign(g, double(linear)));
}

float map_decode(float coded, float gamma) {
  const double g = std::abs(double(coded));
  const double x = g <= 1.0 ? std::pow(g, double(gamma)) : std::exp(double(gamma) * (g - 1.0));
  return float(std::copysign(x, double(coded)));
}

uint32_t cube_level_count(uint32_t face_size) { return uint32_t(std::bit_width(face_size)); }

uint32_t cube_atlas_width(uint32_t face_size, bool coverage) { return (coverage ? 4 : 2) * face_size; }

uint32_t cube_atlas_height(uint32_t face_size) { return kFaces * face_size; }

uint32_t cube_atlas_level_x(uint32_t face_size, uint32_t level) { return 2 * face_size - 2 * (face_size >> level); }

LevelImage cube_atlas(std::span<const Image> levels, bool coverage, float gamma) {
  const uint32_t s = levels.empty() ? 0 : uint32_t(levels[0].width());
  check_face_size(s);
  if (levels.size() != cube_level_count(s))
    throw internal_error("cube atlas of {} levels for faces {} wide", levels.size(), s);
  for (uint32_t l = 0; l < levels.size(); ++l)
    if (uint32_t(levels[l].width()) != s >> l || uint32_t(levels[l].height()) != kFaces * (s >> l))
      throw internal_error("cube atlas: level {} is {}x{}", l, levels[l].width(), levels[l].height());
  // The coded values of every level, then the residuals against the decimated level above.
  const int channels = coverage ? 4 : 3;
  const auto coded = [&](uint32_t l, uint32_t x, uint32_t y, int c) {
    return map_encode(levels[l].at(int(x), int(y))[c], gamma);
  };
  LevelImage atlas(cube_atlas_width(s, coverage), cube_atlas_height(s));
  for (uint32_t l = 0; l < levels.size(); ++l) {
    const uint32_t n = s >> l, x0 = cube_atlas_level_x(s, l);
    for (uint32_t y = 0; y < kFaces * n; ++y)
      for (uint32_t x = 0; x < n; ++x)
        for (int c = 0; c < channels; ++c) {
          const float residual = coded(l, x, y, c) - (l > 0 ? decimated(coded, l, x, y, c) : 0.0f);
          if (c < 3) atlas.at(x0 + x, y, c) = residual;
          else atlas.at(2 * s + x0 + x, y, 0) = residual;
        }
  }
  return atlas;
}

std::vector<Image> cube_levels(const LevelImage& atlas, uint32_t face_size, bool coverage, float gamma) {
  check_face_size(face_size);
  const uint32_t s = face_size;
  if (atlas.width != cube_atlas_width(s, coverage) || atlas.height != cube_atlas_height(s))
    throw internal_error("a {}x{} cube atlas for faces {} wide", atlas.width, atlas.height, s);
  // Decoded coded values level by level: each adds its residual to the decimated level above.
  const uint32_t count = cube_level_count(s);
  std::vector<Image> coded(count);
  const auto at = [&](uint32_t l, uint32_t x, uint32_t y, int c) { return coded[l].at(int(x), int(y))[c]; };
  for (uint32_t l = 0; l < count; ++l) {
    const uint32_t n = s >> l, x0 = cube_atlas_level_x(s, l);
    coded[l] = Image(int(n), int(kFaces * n), glm::vec4(0.0f));
    for (uint32_t y = 0; y < kFaces * n; ++y)
      for (uint32_t x = 0; x < n; ++x) {
        glm::vec4& v = coded[l].at(int(x), int(y));
        for (int c = 0; c < 4; ++c) {
          if (c == 3 && !coverage) continue;
          const float residual = c < 3 ? atlas.at(x0 + x, y, c) : atlas.at(2 * s + x0 + x, y, 0);
          v[c] = residual + (l > 0 ? decimated(at, l, x, y, c) : 0.0f);
        }
      }
  }
  for (Image& level : coded)
    for (glm::vec4& v : level.pixels())
      v = glm::vec4(map_decode(v.r, gamma), map_decode(v.g, gamma), map_decode(v.b, gamma),
                    coverage ? map_decode(v.a, gamma) : 1.0f);
  return coded;
}

}  // namespace rayfold::codec
