#pragma once
// The texture filters Rayfold captures and replays (DESIGN.md section 6).

#include <string_view>

#include "engine/gpu/context.h"

namespace rayfold::gpu {

enum class FilterMode {
  Nearest,      // one texel, finest level
  Bilinear,     // 2×2 texels, finest level only
  Trilinear,    // 2×2 texels on each of the two levels around the LOD
  Anisotropic,  // the device's anisotropic filter (an EWA ellipse on one level on lavapipe)
};
FilterMode parse_filter_mode(std::string_view name);  // throws a usage Error
const char* to_string(FilterMode mode);

enum class AddressMode { Clamp, Repeat };

// The same addressing along both texture axes.
vk::raii::Sampler make_sampler(const Context& context, FilterMode mode, AddressMode address = AddressMode::Clamp,
                               float max_anisotropy = 16.0f);
// Addressing per axis: a chart that keeps the period of one dimension repeats along it only.
vk::raii::Sampler make_sampler(const Context& context, FilterMode mode, AddressMode u, AddressMode v,
                               float max_anisotropy = 16.0f);

}  // namespace rayfold::gpu
