# The player as a library (cache, decoding, texture building, frame drawing, headless and window
# front ends) so the tests drive it directly; rayfold-play is a thin main over it.
find_package(glfw3 REQUIRED)
add_library(rayfold_player STATIC
  frame_renderer.cpp
  headless.cpp
  level_cache.cpp
  level_decoder.cpp
  navigation.cpp
  overlay.cpp
  playback_content.cpp
  player.cpp
  swapchain.cpp
  environment_builder.cpp
  texture_builder.cpp
  trajectory.cpp
  window.cpp)
target_include_directories(rayfold_player PUBLIC ${PROJECT_SOURCE_DIR})
# The player draws and decodes: gpu and codec, not inference or ray tracing (docs/design.md,
# "Layering"); the glass stage will bring Embree to it through trace, on purpose, when it comes.
target_link_libraries(rayfold_player
  PUBLIC rayfold_codec rayfold_codec_raster rayfold_gpu rayfold_scene rayfold_image rayfold_core nlohmann_json::nlohmann_json
  PRIVATE glfw rayfold_shader_constants)
add_dependencies(rayfold_player rayfold_shaders)

add_executable(rayfold-play main.cpp)
target_link_libraries(rayfold-play PRIVATE rayfold_player)

foreach(target rayfold_player rayfold-play)
  rayfold_forbid_links(TARGET ${target} FORBIDDEN rayfold_engine rayfold_infer rayfold_trace embree)
endforeach()
