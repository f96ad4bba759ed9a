#include "engine/gpu/sampler.h"

#include <algorithm>

#include "engine/core/error.h"

namespace rayfold::gpu {

namespace {

vk::SamplerAddressMode vk_address(AddressMode mode) {
  return mode == AddressMode::Repeat ? vk::SamplerAddressMode::eRepeat : vk::SamplerAddressMode::eClampToEdge;
}

}  // namespace

vk::raii::Sampler make_sampler(const Context& context, FilterMode mode, AddressMode address, float max_anisotropy) {
  return make_sampler(context, mode, address, address, max_anisotropy);
}

vk::raii::Sampler make_sampler(const Context& context, FilterMode mode, AddressMode u, AddressMode v,
                               float max_anisotropy) {
  const bool anisotropic = mode == FilterMode::Anisotropic;
  if (anisotropic && !context.info().anisotropy)
    throw device_error("device '{}' has no anisotropic filtering", context.info().name);
  const vk::Filter filter = mode == FilterMode::Nearest ? vk::Filter::eNearest : vk::Filter::eLinear;
  // Nearest and bilinear read the finest level only: maxLod 0 pins them there.
  const bool mipmapped = mode == FilterMode::Trilinear || anisotropic;
  return vk::raii::Sampler(
      context.device(),
      vk::SamplerCreateInfo{.magFilter = filter,
                            .minFilter = filter,
                            .mipmapMode = mipmapped ? vk::SamplerMipmapMode::eLinear : vk::SamplerMipmapMode::eNearest,
                            .addressModeU = vk_address(u),
                            .addressModeV = vk_address(v),
                            // 2D textures never read W; it follows u so the one-mode overload is unchanged.
                            .addressModeW = vk_address(u),
                            .mipLodBias = 0.0f,
                            .anisotropyEnable = anisotropic ? VK_TRUE : VK_FALSE,
                            .maxAnisotropy =
                                anisotropic ? std::min(max_anisotropy, context.info().max_anisotropy) : 1.0f,
                            .compareEnable = VK_FALSE,
                            .minLod = 0.0f,
                            .maxLod = mipmapped ? VK_LOD_CLAMP_NONE : 0.0f,
                            .borderColor = vk::BorderColor::eFloatTransparentBlack,
                            .unnormalizedCoordinates = VK_FALSE});
}

}  // namespace rayfold::gpu
