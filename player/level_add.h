#pragma once
// The push constants of level_add.comp (one pyramid level added onto a running sum), mirroring
// shaders/include/level_add.glsl; the asserts state the offsets GLSL gives them (push constants
// are laid out by std430 rules). The texture and environment-map builders both dispatch it.

#include <cstddef>
#include <cstdint>

namespace rayfold::player {

struct LevelAddParams {
  uint32_t count, first;  // values to add; 1: copy instead (the first level of a sum)
};
static_assert(sizeof(LevelAddParams) == 8);
static_assert(offsetof(LevelAddParams, count) == 0);
static_assert(offsetof(LevelAddParams, first) == 4);

}  // namespace rayfold::player
