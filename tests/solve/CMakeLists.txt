# Eigen is the CPU reference of the solver tests only; the engine does not use it.
find_package(Eigen3 REQUIRED NO_MODULE)
rayfold_add_test(test_solve
  SOURCES least_squares_test.cpp sparse_matrix_test.cpp solve_bench_test.cpp ../support/synthetic_matrix.cpp
  LABELS vulkan
  LIBS Eigen3::Eigen nlohmann_json::nlohmann_json)
add_dependencies(test_solve rayfold-bench-solve)
