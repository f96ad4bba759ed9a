#pragma once
// Vulkan-Hpp with RAII handles: every Vulkan object in Rayfold is owned by a vk::raii type
// (or by a class built from them), so nothing leaks on an exception path.

#define VULKAN_HPP_NO_STRUCT_CONSTRUCTORS
#include <vulkan/vulkan_raii.hpp>
