#pragma once
// Vulkan samplers for the texture filters Rayfold captures and replays
// (docs/design.md, "Rendering matrix and capture").

#include <string_view>

#include "engine/gpu/context.h"
#include "engine/gpu/filter_mode.h"

namespace rayfold::gpu {

enum class AddressMode { Clamp, Repeat };

// The same addressing along both texture axes.
vk::raii::Sampler make_sampler(const Context& context, FilterMode mode, AddressMode address = AddressMode::Clamp,
                               float max_anisotropy = 16.0f);
// Addressing per axis: a chart that keeps the period of one dimension repeats along it only.
vk::raii::Sampler make_sampler(const Context& context, FilterMode mode, AddressMode u, AddressMode v,
                               float max_anisotropy = 16.0f);

}  // namespace rayfold::gpu
