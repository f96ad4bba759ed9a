add_library(rayfold_gpu STATIC
  buffer.cpp
  chart_mip_chain.cpp
  context.cpp
  gpu_image.cpp
  memory.cpp
  object_raster.cpp
  reflector_shading.cpp
  pipeline.cpp
  render_target.cpp
  sampler.cpp
  scene_geometry.cpp
  scene_raster.cpp
  shader_registry.cpp)
target_link_libraries(rayfold_gpu PUBLIC rayfold_scene rayfold_image rayfold_core Vulkan::Vulkan PRIVATE rayfold_shader_constants)
# vulkan_raii.hpp is large; one precompiled header keeps every gpu translation unit fast.
target_precompile_headers(rayfold_gpu PUBLIC vulkan.h)
