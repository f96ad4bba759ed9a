#pragma once
// The scene's textures as the renderer reads them: decoded to linear, bilinear with repeat
// wrapping (glTF's default sampler), from a mip pyramid when the caller gives a footprint.
//
// The first hit and paths that only met mirrors and glass read the full-resolution texture
// (footprint 0: the supersampled pixel filter does the antialiasing). Hits after a diffuse or
// glossy bounce read the level that matches a ray cone's footprint (Akenine-Möller et al.,
// "Texture Level of Detail Strategies for Real-Time Ray Tracing", 2019): such light is an
// integral over a wide lobe already, and a small, cache-resident level keeps the incoherent
// lookups from stalling on memory, which is what texture reads in a path tracer cost.
// Texels whose source is 8-bit (every glTF PNG/JPEG but 16-bit PNGs) are stored as 4 bytes
// decoded through a table, in 4×4-texel tiles (one 64-byte cache line).

#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "engine/image/image.h"
#include "engine/scene/scene.h"

namespace rayfold {

class TextureSet {
 public:
  explicit TextureSet(const Scene& scene);

  // Linear RGBA of texture `index` at glTF texture coordinates uv (v = 0 is the top row),
  // filtered over `footprint` (a width in uv units; 0: the finest level); index < 0 gives white.
  glm::vec4 sample(int index, glm::vec2 uv, float footprint = 0.0f) const;
  // The texture's mean linear colour (for weighting textured emitters by power).
  glm::vec3 mean(int index) const;
  int levels(int index) const;  // mip levels, 1 for a 1×1 texture

 private:
  struct Level {
    int width = 0;
    int height = 0;
    size_t tiles_x = 0;                         // 4×4 tiles per row; texels are stored tile by tile
    std::vector<std::array<uint8_t, 4>> bytes;  // 8-bit texels, colour encoded as the file's
    std::vector<glm::vec4> linear;              // otherwise: linear floats
  };
  struct Stored {
    bool srgb = true;
    std::vector<Level> levels;  // finest first
    glm::vec3 mean{1.0f};
  };

  static size_t tiled_index(const Level& l, int x, int y) {
    const auto ux = static_cast<size_t>(x), uy = static_cast<size_t>(y);
    return (((uy >> 2) * l.tiles_x + (ux >> 2)) << 4) | ((uy & 3) << 2) | (ux & 3);
  }
  glm::vec4 texel(const Stored& t, const Level& l, int x, int y) const {
    const size_t i = tiled_index(l, x, y);
    if (l.bytes.empty()) return l.linear[i];
    const std::array<uint8_t, 4>& b = l.bytes[i];
    const std::array<float, 256>& colour = t.srgb ? srgb_decode_ : linear_decode_;
    return {colour[b[0]], colour[b[1]], colour[b[2]], linear_decode_[b[3]]};
  }
  glm::vec4 bilinear(const Stored& t, const Level& l, glm::vec2 uv) const;

  std::vector<Stored> textures_;
  std::array<float, 256> srgb_decode_;
  std::array<float, 256> linear_decode_;
};

}  // namespace rayfold
