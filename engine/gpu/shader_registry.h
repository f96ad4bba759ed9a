#pragma once
// Finds the SPIR-V that the build compiled from shaders/ and hands it out by name
// ("scale_add.comp"). The directory is RAYFOLD_SHADER_DIR if set, otherwise
// <executable>/../share/rayfold/shaders, which holds in the build tree and in an install.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/gpu/vulkan.h"

namespace rayfold::gpu {

std::filesystem::path shader_directory();
// The words of <name>.spv; cached after the first load. Throws an internal Error if missing.
const std::vector<uint32_t>& load_spirv(const std::string& name);
vk::raii::ShaderModule make_shader_module(const vk::raii::Device& device, const std::string& name);

}  // namespace rayfold::gpu
