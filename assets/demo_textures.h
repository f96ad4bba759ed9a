#pragma once
// Procedural base-colour textures for the demo scene, and their PNG encoding. Each pattern is
// evaluated in the object's own units (metres on the floor and walls) through the inverse of
// its UV layout, so features keep their real size however the layout stretches the texture.

#include <cstdint>
#include <vector>

#include <glm/vec2.hpp>

namespace rayfold::demo {

// 8-bit sRGB, three channels, rows top to bottom (the row at v = 0 first, as glTF samples it).
struct Rgb8Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;
};

// Checkerboard tiles of pale marble and dark slate with grout lines, for a floor of `extent`
// metres (u, v) laid from its v = 0 edge with square tiles of `tile_size` metres.
Rgb8Image make_floor_texture(int size, glm::vec2 extent, float tile_size);

// Striped wallpaper with a small flower motif above a painted skirting board, for a strip of
// walls `length` metres long (u) and `height` metres high (v = 0 at the top).
Rgb8Image make_wallpaper_texture(int width, int height, float length, float wall_height);

// Wood with growth rings and fibres running along u.
Rgb8Image make_wood_texture(int size);

// PNG bytes of the image, through stb_image_write (deterministic: no timestamps or metadata).
std::vector<uint8_t> encode_png(const Rgb8Image& image);

}  // namespace rayfold::demo
