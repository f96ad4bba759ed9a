# What every test shares: gtest's main, where the source tree and shared/ are, temp dirs.
add_library(rayfold_test_support STATIC test_main.cpp test_paths.cpp tiny_space.cpp)
target_link_libraries(rayfold_test_support PUBLIC rayfold_core GTest::gtest nlohmann_json::nlohmann_json)
target_include_directories(rayfold_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(rayfold_test_support PRIVATE
  RAYFOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RAYFOLD_BINARY_DIR="${PROJECT_BINARY_DIR}")
