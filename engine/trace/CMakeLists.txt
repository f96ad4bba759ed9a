add_library(rayfold_trace STATIC
  bsdf.cpp
  camera.cpp
  embree_scene.cpp
  gold_layers.cpp
  gold_renderer.cpp
  lights.cpp
  texture.cpp
  texture_tracer.cpp)
target_link_libraries(rayfold_trace
  PUBLIC rayfold_scene rayfold_image rayfold_core
  # Embree stays private to the library; the benchmark links it itself for its bare loop.
  PRIVATE embree)
