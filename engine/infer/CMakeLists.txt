add_library(rayfold_infer STATIC
  cgls_solver.cpp
  device_sparse_matrix.cpp
  display_filter.cpp
  forward_mapping.cpp
  host_cgls_solver.cpp
  least_squares.cpp
  regularized_system.cpp
  rendering_matrix.cpp
  solve_kernels.cpp
  sparse_matrix.cpp
  environment_capture.cpp
  environment_inference.cpp
  probe_passes.cpp
  texel_id_capture.cpp
  texture_inference.cpp
  chart.cpp
  min_area_rectangle.cpp
  visibility.cpp)
target_link_libraries(rayfold_infer PUBLIC rayfold_gpu rayfold_scene rayfold_image rayfold_core PRIVATE rayfold_shader_constants)
