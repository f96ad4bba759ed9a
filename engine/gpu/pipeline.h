#pragma once
// Compute and graphics pipelines with one push-descriptor set each: a pass states its
// bindings once and pushes the resources when it records, so no descriptor pools exist.

#include <cstdint>
#include <string>
#include <vector>

#include "engine/gpu/buffer.h"
#include "engine/gpu/gpu_image.h"

namespace rayfold::gpu {

// The resources a pass binds, in binding order 0, 1, 2, ...
class DescriptorWrites {
 public:
  DescriptorWrites& storage_buffer(uint32_t binding, const Buffer& buffer);
  DescriptorWrites& uniform_buffer(uint32_t binding, const Buffer& buffer);
  DescriptorWrites& sampled_image(uint32_t binding, const GpuImage& image, vk::Sampler sampler);
  DescriptorWrites& storage_image(uint32_t binding, const GpuImage& image);

  // Records vkCmdPushDescriptorSetKHR for set 0 of `layout`.
  void push(const vk::raii::CommandBuffer& cmd, vk::PipelineBindPoint point, vk::PipelineLayout layout) const;

 private:
  struct Entry {
    uint32_t binding;
    vk::DescriptorType type;
    vk::DescriptorBufferInfo buffer;
    vk::DescriptorImageInfo image;
  };
  std::vector<Entry> entries_;
};

// Descriptor set layout + pipeline layout shared by both pipeline kinds.
class PipelineInterface {
 public:
  PipelineInterface(const Context& context, const std::vector<vk::DescriptorType>& bindings,
                    vk::ShaderStageFlags stages, uint32_t push_constant_bytes);
  vk::PipelineLayout layout() const { return *layout_; }
  vk::ShaderStageFlags stages() const { return stages_; }
  uint32_t push_constant_bytes() const { return push_constant_bytes_; }

 private:
  vk::raii::DescriptorSetLayout set_layout_ = nullptr;
  vk::raii::PipelineLayout layout_ = nullptr;
  vk::ShaderStageFlags stages_;
  uint32_t push_constant_bytes_;
};

class ComputePipeline {
 public:
  ComputePipeline(const Context& context, const std::string& shader, const std::vector<vk::DescriptorType>& bindings,
                  uint32_t push_constant_bytes = 0);

  void bind(const vk::raii::CommandBuffer& cmd, const DescriptorWrites& writes) const;
  template <typename T>
  void push_constants(const vk::raii::CommandBuffer& cmd, const T& value) const {
    cmd.pushConstants<T>(interface_.layout(), vk::ShaderStageFlagBits::eCompute, 0, value);
  }
  vk::PipelineLayout layout() const { return interface_.layout(); }

 private:
  PipelineInterface interface_;
  vk::raii::Pipeline pipeline_ = nullptr;
};

struct GraphicsPipelineDesc {
  std::string vertex_shader;
  std::string fragment_shader;
  std::vector<vk::Format> color_formats;
  vk::Format depth_format = vk::Format::eUndefined;
  uint32_t vertex_stride = 0;  // 0: no vertex buffer (the shader makes its vertices)
  std::vector<vk::VertexInputAttributeDescription> attributes;
  std::vector<vk::DescriptorType> bindings;
  uint32_t push_constant_bytes = 0;
  vk::CullModeFlags cull = vk::CullModeFlagBits::eNone;
  bool depth_test = true;
  bool depth_write = true;
  vk::CompareOp depth_compare = vk::CompareOp::eLess;
};

class GraphicsPipeline {
 public:
  GraphicsPipeline(const Context& context, const GraphicsPipelineDesc& desc);

  // Binds the pipeline, the resources, and a viewport/scissor covering width×height.
  void bind(const vk::raii::CommandBuffer& cmd, const DescriptorWrites& writes, uint32_t width, uint32_t height) const;
  template <typename T>
  void push_constants(const vk::raii::CommandBuffer& cmd, const T& value) const {
    cmd.pushConstants<T>(interface_.layout(), interface_.stages(), 0, value);
  }
  vk::PipelineLayout layout() const { return interface_.layout(); }

 private:
  PipelineInterface interface_;
  vk::raii::Pipeline pipeline_ = nullptr;
};

}  // namespace rayfold::gpu
