#pragma once
// The texture filters Rayfold captures and replays
// (docs/design.md, "Rendering matrix and capture"). Apart from the Vulkan sampler code so that
// content descriptions (engine/codec) can name a filter without Vulkan.

#include <string_view>

#include "engine/core/error.h"

namespace rayfold::gpu {

enum class FilterMode {
  Nearest,      // one texel, finest level
  Bilinear,     // 2×2 texels, finest level only
  Trilinear,    // 2×2 texels on each of the two levels around the LOD
  Anisotropic,  // the device's anisotropic filter (an EWA ellipse on one level on lavapipe)
};

inline FilterMode parse_filter_mode(std::string_view name) {  // throws a usage Error
  if (name == "nearest") return FilterMode::Nearest;
  if (name == "bilinear") return FilterMode::Bilinear;
  if (name == "trilinear") return FilterMode::Trilinear;
  if (name == "anisotropic") return FilterMode::Anisotropic;
  throw usage_error("unknown filter '{}' (expected nearest, bilinear, trilinear or anisotropic)", name);
}

inline const char* to_string(FilterMode mode) {
  switch (mode) {
    case FilterMode::Nearest: return "nearest";
    case FilterMode::Bilinear: return "bilinear";
    case FilterMode::Trilinear: return "trilinear";
    case FilterMode::Anisotropic: return "anisotropic";
  }
  return "?";
}

}  // namespace rayfold::gpu
