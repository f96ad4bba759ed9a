#pragma once
// A float RGBA image, row-major with the top row first (as EXR and PNG store them and as a
// Vulkan framebuffer reads back). Values are linear radiance unless a name says otherwise.

#include <cassert>
#include <cstddef>
#include <span>
#include <vector>

#include <glm/vec4.hpp>

namespace rayfold {

class Image {
 public:
  Image() = default;
  Image(int width, int height, glm::vec4 fill = glm::vec4(0.0f))
      : width_(width), height_(height), pixels_(static_cast<size_t>(width) * static_cast<size_t>(height), fill) {
    assert(width >= 0 && height >= 0);
  }

  int width() const { return width_; }
  int height() const { return height_; }
  size_t pixel_count() const { return pixels_.size(); }
  bool empty() const { return pixels_.empty(); }

  glm::vec4& at(int x, int y) { return pixels_[index(x, y)]; }
  const glm::vec4& at(int x, int y) const { return pixels_[index(x, y)]; }

  std::span<glm::vec4> pixels() { return pixels_; }
  std::span<const glm::vec4> pixels() const { return pixels_; }
  // The same storage as 4·width·height floats, for upload and file I/O.
  std::span<float> floats() { return {reinterpret_cast<float*>(pixels_.data()), pixels_.size() * 4}; }
  std::span<const float> floats() const { return {reinterpret_cast<const float*>(pixels_.data()), pixels_.size() * 4}; }

 private:
  size_t index(int x, int y) const {
    assert(x >= 0 && x < width_ && y >= 0 && y < height_);
    return static_cast<size_t>(y) * static_cast<size_t>(width_) + static_cast<size_t>(x);
  }

  int width_ = 0;
  int height_ = 0;
  std::vector<glm::vec4> pixels_;
};

static_assert(sizeof(glm::vec4) == 4 * sizeof(float), "Image::floats() relies on packed vec4");

}  // namespace rayfold
