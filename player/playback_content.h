#pragma once
// What the player plays: a compiled `.rfpack` opened and checked, with its scene loaded from the
// pack's own glTF binary and its parameter space bound to that scene. Opening fails with one
// bad-input line naming the file before anything touches a display.

#include <filesystem>

#include "engine/codec/rfpack.h"
#include "engine/scene/parameter_space.h"
#include "engine/scene/scene.h"

namespace rayfold::player {

struct PlaybackContent {
  static PlaybackContent open(const std::filesystem::path& path);

  codec::Rfpack pack;
  Scene scene;
  ParameterSpace space;
};

}  // namespace rayfold::player
