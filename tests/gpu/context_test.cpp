#include <cstddef>
#include <random>

#include "engine/core/error.h"

#include "engine/gpu/buffer.h"
#include "engine/gpu/gpu_image.h"
#include "engine/gpu/pipeline.h"
#include "shaders/constants.h"  // generated from shaders/include/*.glsl
#include "tests/support/vulkan_fixture.h"

namespace rayfold {
namespace {

using test::VulkanTest;

// Mirrors shaders/include/scale_add.glsl; the asserts state the offsets GLSL gives it.
struct ScaleAddParams {
  uint32_t count;
  float a, b;
};
static_assert(sizeof(ScaleAddParams) == 12);
static_assert(offsetof(ScaleAddParams, count) == 0);
static_assert(offsetof(ScaleAddParams, a) == 4);
static_assert(offsetof(ScaleAddParams, b) == 8);

TEST_F(VulkanTest, LavapipeIsSelectedWithValidationOn) {
  EXPECT_TRUE(context().info().is_cpu());
  EXPECT_NE(context().info().name.find("llvmpipe"), std::string::npos) << context().info().name;
  EXPECT_TRUE(context().validation_enabled());
  EXPECT_GE(context().info().max_storage_range, 128ull << 20);
}

TEST_F(VulkanTest, ComputeRoundTripOfOneMillionFloats) {
  constexpr uint32_t n = 1u << 20;
  std::vector<float> x(n);
  std::mt19937 rng(1234);
  std::uniform_real_distribution<float> uniform(-1000.0f, 1000.0f);
  for (float& v : x) v = uniform(rng);

  gpu::Buffer input(context(), n * sizeof(float), vk::BufferUsageFlagBits::eStorageBuffer, gpu::MemoryUse::DeviceLocal);
  gpu::Buffer output(context(), n * sizeof(float), vk::BufferUsageFlagBits::eStorageBuffer,
                     gpu::MemoryUse::DeviceLocal);
  input.upload(context(), std::span<const float>(x));

  const ScaleAddParams params{n, 2.0f, 1.0f};
  gpu::ComputePipeline pipeline(context(), "scale_add.comp",
                                {vk::DescriptorType::eStorageBuffer, vk::DescriptorType::eStorageBuffer},
                                sizeof(ScaleAddParams));
  context().submit_and_wait([&](const vk::raii::CommandBuffer& cmd) {
    pipeline.bind(cmd, gpu::DescriptorWrites().storage_buffer(0, input).storage_buffer(1, output));
    pipeline.push_constants(cmd, params);
    cmd.dispatch((n + glsl::scale_add::kGroupSize - 1) / glsl::scale_add::kGroupSize, 1, 1);
  });
  const auto y = output.download<float>(context(), n);
  // 2x is exact, so y = 2x + 1 has one rounding with or without a fused multiply-add.
  size_t mismatches = 0;
  for (uint32_t i = 0; i < n; ++i) mismatches += y[i] != 2.0f * x[i] + 1.0f;
  EXPECT_EQ(mismatches, 0u);
}

TEST_F(VulkanTest, SubAllocatorReusesFreedRanges) {
  auto& allocator = context().allocator();
  const auto reserved_before = allocator.bytes_reserved();
  {
    std::vector<gpu::Buffer> buffers;
    for (int i = 0; i < 16; ++i)
      buffers.emplace_back(context(), 1 << 20, vk::BufferUsageFlagBits::eStorageBuffer, gpu::MemoryUse::DeviceLocal);
    EXPECT_GE(allocator.bytes_in_use(), 16u << 20);
  }
  const auto in_use_after = allocator.bytes_in_use();
  gpu::Buffer again(context(), 8 << 20, vk::BufferUsageFlagBits::eStorageBuffer, gpu::MemoryUse::DeviceLocal);
  // The freed megabytes coalesced: the 8 MiB buffer fit without a new block.
  EXPECT_EQ(allocator.bytes_reserved(), std::max<vk::DeviceSize>(reserved_before, 64ull << 20));
  EXPECT_EQ(in_use_after, 0u);
}

TEST_F(VulkanTest, OversizedStorageBufferIsADeviceError) {
  try {
    gpu::Buffer huge(context(), context().info().max_storage_range + 16, vk::BufferUsageFlagBits::eStorageBuffer,
                     gpu::MemoryUse::DeviceLocal);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Device);
    EXPECT_NE(std::string(e.what()).find("binding limit"), std::string::npos) << e.what();
  }
}

TEST(DevicePreference, ParsesNamesAndRejectsOthers) {
  EXPECT_EQ(gpu::parse_device_preference("cpu"), gpu::DevicePreference::Cpu);
  EXPECT_EQ(gpu::parse_device_preference("gpu"), gpu::DevicePreference::Gpu);
  EXPECT_EQ(gpu::parse_device_preference("auto"), gpu::DevicePreference::Auto);
  EXPECT_THROW(gpu::parse_device_preference("tpu"), Error);
}

}  // namespace
}  // namespace rayfold

namespace rayfold {
namespace {

// Cube maps with full MIP chains (docs/design.md, "Environment maps"): every face and
// level uploads and reads back bit-exactly, with the cube view created and validation silent.
using CubeMap = test::VulkanTest;

TEST_F(CubeMap, FacesAndLevelsRoundTrip) {
  constexpr uint32_t size = 16;
  const uint32_t levels = gpu::full_mip_count(size, size);
  gpu::GpuImage cube(context(), gpu::ImageDesc{.format = vk::Format::eR32G32B32A32Sfloat,
                                               .width = size,
                                               .height = size,
                                               .mip_levels = levels,
                                               .cube = true});
  EXPECT_EQ(cube.layers(), 6u);
  std::vector<std::vector<std::byte>> written;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> uniform(-4.0f, 4.0f);
  for (uint32_t face = 0; face < 6; ++face)
    for (uint32_t level = 0; level < levels; ++level) {
      const uint32_t s = gpu::mip_size(size, level);
      std::vector<float> texels(size_t{s} * s * 4);
      for (float& t : texels) t = uniform(rng);
      const auto bytes = std::as_bytes(std::span(texels));
      written.emplace_back(bytes.begin(), bytes.end());
      cube.upload_level(context(), level, face, bytes);
    }
  size_t i = 0;
  for (uint32_t face = 0; face < 6; ++face)
    for (uint32_t level = 0; level < levels; ++level)
      EXPECT_EQ(cube.download_level(context(), level, face), written[i++]);
}

}  // namespace
}  // namespace rayfold
