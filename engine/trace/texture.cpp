#include "engine/trace/texture.h"

#include <algorithm>
#include <cmath>

#include "engine/image/color.h"

namespace rayfold {
namespace {

// Each coarser level box-filters 2×2 texels of the finer one in linear space (an odd last
// row or column is folded into its neighbour by clamping).
Image downsample(const Image& fine) {
  const int w = std::max(1, fine.width() / 2), h = std::max(1, fine.height() / 2);
  Image coarse(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int x0 = std::min(2 * x, fine.width() - 1), x1 = std::min(2 * x + 1, fine.width() - 1);
      const int y0 = std::min(2 * y, fine.height() - 1), y1 = std::min(2 * y + 1, fine.height() - 1);
      coarse.at(x, y) = 0.25f * (fine.at(x0, y0) + fine.at(x1, y0) + fine.at(x0, y1) + fine.at(x1, y1));
    }
  return coarse;
}

// The byte whose decoded value is nearest to `value` (decode is increasing).
uint8_t encode(float value, const std::array<float, 256>& decode) {
  const auto it = std::lower_bound(decode.begin(), decode.end(), value);
  if (it == decode.begin()) return 0;
  if (it == decode.end()) return 255;
  const auto above = static_cast<size_t>(it - decode.begin());
  return static_cast<uint8_t>(value - decode[above - 1] <= *it - value ? above - 1 : above);
}

}  // namespace

TextureSet::TextureSet(const Scene& scene) {
  for (int i = 0; i < 256; ++i) {
    linear_decode_[static_cast<size_t>(i)] = static_cast<float>(i) / 255.0f;
    srgb_decode_[static_cast<size_t>(i)] = srgb_to_linear(static_cast<float>(i) / 255.0f);
  }
  textures_.reserve(scene.textures.size());
  for (const Texture& texture : scene.textures) {
    Stored t;
    t.srgb = texture.srgb;
    // 8-bit sources arrive as k/255; anything else (16-bit) keeps full precision.
    bool eight_bit = true;
    for (const glm::vec4& p : texture.image.pixels())
      for (int c = 0; c < 4 && eight_bit; ++c) {
        const float k = std::round(p[c] * 255.0f);
        eight_bit = k >= 0.0f && k <= 255.0f && std::abs(p[c] * 255.0f - k) < 1e-3f;
      }
    // Decoding before filtering is what a GPU's sRGB formats do: every level and every bilinear
    // weight averages linear values. 8-bit texels decode through the table (no pow per texel).
    Image linear = texture.image;
    if (eight_bit) {
      const std::array<float, 256>& colour = t.srgb ? srgb_decode_ : linear_decode_;
      for (glm::vec4& p : linear.pixels())
        for (int c = 0; c < 3; ++c) p[c] = colour[static_cast<size_t>(std::lround(p[c] * 255.0f))];
    } else if (t.srgb) {
      linear = srgb_to_linear(std::move(linear));
    }
    for (bool finest = true; !linear.empty(); finest = false) {
      Level level;
      level.width = linear.width();
      level.height = linear.height();
      level.tiles_x = static_cast<size_t>((level.width + 3) / 4);
      const size_t stored = level.tiles_x * static_cast<size_t>((level.height + 3) / 4) * 16;
      if (eight_bit) {
        level.bytes.resize(stored);
        for (int y = 0; y < level.height; ++y)
          for (int x = 0; x < level.width; ++x) {
            std::array<uint8_t, 4>& b = level.bytes[tiled_index(level, x, y)];
            if (finest) {  // the file's bytes exactly
              for (int c = 0; c < 4; ++c)
                b[static_cast<size_t>(c)] = static_cast<uint8_t>(std::lround(texture.image.at(x, y)[c] * 255.0f));
            } else {
              const glm::vec4 p = linear.at(x, y);
              for (int c = 0; c < 3; ++c)
                b[static_cast<size_t>(c)] = encode(p[c], t.srgb ? srgb_decode_ : linear_decode_);
              b[3] = encode(p.a, linear_decode_);
            }
          }
      } else {
        level.linear.resize(stored);
        for (int y = 0; y < level.height; ++y)
          for (int x = 0; x < level.width; ++x) level.linear[tiled_index(level, x, y)] = linear.at(x, y);
      }
      t.levels.push_back(std::move(level));
      if (linear.width() == 1 && linear.height() == 1) {
        t.mean = glm::vec3(linear.at(0, 0));
        break;
      }
      linear = downsample(linear);
    }
    textures_.push_back(std::move(t));
  }
}

glm::vec4 TextureSet::bilinear(const Stored& t, const Level& l, glm::vec2 uv) const {
  // Repeat wrapping in float first, so the texel indices need no integer division.
  float u = uv.x - std::floor(uv.x), v = uv.y - std::floor(uv.y);
  if (!(u >= 0.0f && v >= 0.0f)) return glm::vec4(1.0f);  // NaN or infinite coordinates
  if (u >= 1.0f) u = 0.0f;                                // a tiny negative coordinate rounds up to 1
  if (v >= 1.0f) v = 0.0f;
  // Texel centres sit at (i + 0.5) / size, so x ∈ [−0.5, width − 0.5).
  const float x = u * static_cast<float>(l.width) - 0.5f, y = v * static_cast<float>(l.height) - 0.5f;
  const float fx = std::floor(x), fy = std::floor(y);
  const float tx = x - fx, ty = y - fy;
  int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  int x1 = x0 + 1, y1 = y0 + 1;
  if (x0 < 0) x0 = l.width - 1;
  if (y0 < 0) y0 = l.height - 1;
  if (x1 >= l.width) x1 = 0;
  if (y1 >= l.height) y1 = 0;
  const glm::vec4 top = (1.0f - tx) * texel(t, l, x0, y0) + tx * texel(t, l, x1, y0);
  const glm::vec4 bottom = (1.0f - tx) * texel(t, l, x0, y1) + tx * texel(t, l, x1, y1);
  return (1.0f - ty) * top + ty * bottom;
}

glm::vec4 TextureSet::sample(int index, glm::vec2 uv, float footprint) const {
  if (index < 0 || static_cast<size_t>(index) >= textures_.size()) return glm::vec4(1.0f);
  const Stored& t = textures_[static_cast<size_t>(index)];
  if (t.levels.empty()) return glm::vec4(1.0f);
  const Level& finest = t.levels.front();
  // The level whose texel spans the footprint, blended trilinearly with the next.
  const float texels = footprint * std::sqrt(static_cast<float>(finest.width) * static_cast<float>(finest.height));
  if (!(texels > 1.0f)) return bilinear(t, finest, uv);
  const float lod = std::min(std::log2(texels), static_cast<float>(t.levels.size() - 1));
  const auto lower = static_cast<size_t>(lod);
  const float blend = lod - static_cast<float>(lower);
  const glm::vec4 a = bilinear(t, t.levels[lower], uv);
  if (lower + 1 >= t.levels.size() || blend <= 0.0f) return a;
  return (1.0f - blend) * a + blend * bilinear(t, t.levels[lower + 1], uv);
}

glm::vec3 TextureSet::mean(int index) const {
  if (index < 0 || static_cast<size_t>(index) >= textures_.size()) return glm::vec3(1.0f);
  return textures_[static_cast<size_t>(index)].mean;
}

int TextureSet::levels(int index) const {
  if (index < 0 || static_cast<size_t>(index) >= textures_.size()) return 0;
  return static_cast<int>(textures_[static_cast<size_t>(index)].levels.size());
}

}  // namespace rayfold
