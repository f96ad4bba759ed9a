# tests/bench: filled in by its owner

# rayfold-bench-solve: the texture solver's product bandwidth and CG iterations.
add_executable(rayfold-bench-solve solve_bench.cpp ../solve/synthetic_matrix.cpp)
target_link_libraries(rayfold-bench-solve PRIVATE rayfold_engine nlohmann_json::nlohmann_json)
add_dependencies(rayfold-bench-solve rayfold_shaders)
