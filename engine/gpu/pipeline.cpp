#include "engine/gpu/pipeline.h"

#include "engine/core/error.h"
#include "engine/gpu/shader_registry.h"

namespace rayfold::gpu {

DescriptorWrites& DescriptorWrites::storage_buffer(uint32_t binding, const Buffer& buffer) {
  entries_.push_back({binding, vk::DescriptorType::eStorageBuffer, {buffer.handle(), 0, VK_WHOLE_SIZE}, {}});
  return *this;
}

DescriptorWrites& DescriptorWrites::uniform_buffer(uint32_t binding, const Buffer& buffer) {
  entries_.push_back({binding, vk::DescriptorType::eUniformBuffer, {buffer.handle(), 0, VK_WHOLE_SIZE}, {}});
  return *this;
}

DescriptorWrites& DescriptorWrites::sampled_image(uint32_t binding, const GpuImage& image, vk::Sampler sampler) {
  entries_.push_back({binding,
                      vk::DescriptorType::eCombinedImageSampler,
                      {},
                      {sampler, image.view(), vk::ImageLayout::eShaderReadOnlyOptimal}});
  return *this;
}

DescriptorWrites& DescriptorWrites::storage_image(uint32_t binding, const GpuImage& image) {
  entries_.push_back(
      {binding, vk::DescriptorType::eStorageImage, {}, {nullptr, image.view(), vk::ImageLayout::eGeneral}});
  return *this;
}

void DescriptorWrites::push(const vk::raii::CommandBuffer& cmd, vk::PipelineBindPoint point,
                            vk::PipelineLayout layout) const {
  if (entries_.empty()) return;
  std::vector<vk::WriteDescriptorSet> writes;
  writes.reserve(entries_.size());
  for (const Entry& e : entries_) {
    const bool is_buffer = e.type == vk::DescriptorType::eStorageBuffer || e.type == vk::DescriptorType::eUniformBuffer;
    writes.push_back(vk::WriteDescriptorSet{.dstBinding = e.binding,
                                            .descriptorCount = 1,
                                            .descriptorType = e.type,
                                            .pImageInfo = is_buffer ? nullptr : &e.image,
                                            .pBufferInfo = is_buffer ? &e.buffer : nullptr});
  }
  cmd.pushDescriptorSetKHR(point, layout, 0, writes);
}

PipelineInterface::PipelineInterface(const Context& context, const std::vector<vk::DescriptorType>& bindings,
                                     vk::ShaderStageFlags stages, uint32_t push_constant_bytes)
    : stages_(stages), push_constant_bytes_(push_constant_bytes) {
  std::vector<vk::DescriptorSetLayoutBinding> layout_bindings;
  for (uint32_t i = 0; i < bindings.size(); ++i)
    layout_bindings.push_back(
        {.binding = i, .descriptorType = bindings[i], .descriptorCount = 1, .stageFlags = stages});
  set_layout_ = vk::raii::DescriptorSetLayout(
      context.device(),
      vk::DescriptorSetLayoutCreateInfo{.flags = vk::DescriptorSetLayoutCreateFlagBits::ePushDescriptorKHR,
                                        .bindingCount = static_cast<uint32_t>(layout_bindings.size()),
                                        .pBindings = layout_bindings.data()});
  const vk::PushConstantRange range{.stageFlags = stages, .offset = 0, .size = push_constant_bytes};
  const vk::DescriptorSetLayout set = *set_layout_;
  layout_ = vk::raii::PipelineLayout(context.device(), vk::PipelineLayoutCreateInfo{.setLayoutCount = 1,
                                                                                    .pSetLayouts = &set,
                                                                                    .pushConstantRangeCount =
                                                                                        push_constant_bytes ? 1u : 0u,
                                                                                    .pPushConstantRanges = &range});
}

ComputePipeline::ComputePipeline(const Context& context, const std::string& shader,
                                 const std::vector<vk::DescriptorType>& bindings, uint32_t push_constant_bytes)
    : interface_(context, bindings, vk::ShaderStageFlagBits::eCompute, push_constant_bytes) {
  const vk::raii::ShaderModule module = make_shader_module(context.device(), shader);
  pipeline_ = vk::raii::Pipeline(context.device(), nullptr,
                                 vk::ComputePipelineCreateInfo{.stage = {.stage = vk::ShaderStageFlagBits::eCompute,
                                                                         .module = *module,
                                                                         .pName = "main"},
                                                               .layout = interface_.layout()});
}

void ComputePipeline::bind(const vk::raii::CommandBuffer& cmd, const DescriptorWrites& writes) const {
  cmd.bindPipeline(vk::PipelineBindPoint::eCompute, *pipeline_);
  writes.push(cmd, vk::PipelineBindPoint::eCompute, interface_.layout());
}

GraphicsPipeline::GraphicsPipeline(const Context& context, const GraphicsPipelineDesc& desc)
    : interface_(context, desc.bindings, vk::ShaderStageFlagBits::eVertex | vk::ShaderStageFlagBits::eFragment,
                 desc.push_constant_bytes) {
  const vk::raii::ShaderModule vertex = make_shader_module(context.device(), desc.vertex_shader);
  const vk::raii::ShaderModule fragment = make_shader_module(context.device(), desc.fragment_shader);
  const vk::PipelineShaderStageCreateInfo stages[] = {
      {.stage = vk::ShaderStageFlagBits::eVertex, .module = *vertex, .pName = "main"},
      {.stage = vk::ShaderStageFlagBits::eFragment, .module = *fragment, .pName = "main"}};

  const vk::VertexInputBindingDescription vertex_binding{.binding = 0,
                                                         .stride = desc.vertex_stride,
                                                         .inputRate = vk::VertexInputRate::eVertex};
  const vk::PipelineVertexInputStateCreateInfo vertex_input{.vertexBindingDescriptionCount =
                                                                desc.vertex_stride ? 1u : 0u,
                                                            .pVertexBindingDescriptions = &vertex_binding,
                                                            .vertexAttributeDescriptionCount =
                                                                static_cast<uint32_t>(desc.attributes.size()),
                                                            .pVertexAttributeDescriptions = desc.attributes.data()};
  const vk::PipelineInputAssemblyStateCreateInfo assembly{.topology = vk::PrimitiveTopology::eTriangleList};
  const vk::PipelineViewportStateCreateInfo viewport{.viewportCount = 1, .scissorCount = 1};
  const vk::PipelineRasterizationStateCreateInfo raster{.polygonMode = vk::PolygonMode::eFill,
                                                        .cullMode = desc.cull,
                                                        .frontFace = vk::FrontFace::eCounterClockwise,
                                                        .lineWidth = 1.0f};
  const vk::PipelineMultisampleStateCreateInfo multisample{.rasterizationSamples = vk::SampleCountFlagBits::e1};
  const bool has_depth = desc.depth_format != vk::Format::eUndefined;
  const vk::PipelineDepthStencilStateCreateInfo depth{.depthTestEnable = has_depth && desc.depth_test,
                                                      .depthWriteEnable = has_depth && desc.depth_write,
                                                      .depthCompareOp = desc.depth_compare};
  const std::vector<vk::PipelineColorBlendAttachmentState> blend(
      desc.color_formats.size(),
      vk::PipelineColorBlendAttachmentState{.blendEnable = VK_FALSE,
                                            .colorWriteMask =
                                                vk::ColorComponentFlagBits::eR | vk::ColorComponentFlagBits::eG |
                                                vk::ColorComponentFlagBits::eB | vk::ColorComponentFlagBits::eA});
  const vk::PipelineColorBlendStateCreateInfo blending{.attachmentCount = static_cast<uint32_t>(blend.size()),
                                                       .pAttachments = blend.data()};
  const vk::DynamicState dynamic_states[] = {vk::DynamicState::eViewport, vk::DynamicState::eScissor};
  const vk::PipelineDynamicStateCreateInfo dynamic{.dynamicStateCount = 2, .pDynamicStates = dynamic_states};
  const vk::PipelineRenderingCreateInfo rendering{.colorAttachmentCount =
                                                      static_cast<uint32_t>(desc.color_formats.size()),
                                                  .pColorAttachmentFormats = desc.color_formats.data(),
                                                  .depthAttachmentFormat = desc.depth_format};
  pipeline_ = vk::raii::Pipeline(context.device(), nullptr,
                                 vk::GraphicsPipelineCreateInfo{.pNext = &rendering,
                                                                .stageCount = 2,
                                                                .pStages = stages,
                                                                .pVertexInputState = &vertex_input,
                                                                .pInputAssemblyState = &assembly,
                                                                .pViewportState = &viewport,
                                                                .pRasterizationState = &raster,
                                                                .pMultisampleState = &multisample,
                                                                .pDepthStencilState = &depth,
                                                                .pColorBlendState = &blending,
                                                                .pDynamicState = &dynamic,
                                                                .layout = interface_.layout()});
}

void GraphicsPipeline::bind(const vk::raii::CommandBuffer& cmd, const DescriptorWrites& writes, uint32_t width,
                            uint32_t height) const {
  cmd.bindPipeline(vk::PipelineBindPoint::eGraphics, *pipeline_);
  writes.push(cmd, vk::PipelineBindPoint::eGraphics, interface_.layout());
  cmd.setViewport(0, vk::Viewport{0.0f, 0.0f, static_cast<float>(width), static_cast<float>(height), 0.0f, 1.0f});
  cmd.setScissor(0, vk::Rect2D{{0, 0}, {width, height}});
}

}  // namespace rayfold::gpu
