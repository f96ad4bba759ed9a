# What every test shares: gtest's main, where the source tree and shared/ are, temp dirs.
add_library(rayfold_test_support STATIC test_main.cpp test_paths.cpp tiny_space.cpp)
target_link_libraries(rayfold_test_support PUBLIC rayfold_core GTest::gtest nlohmann_json::nlohmann_json)
target_include_directories(rayfold_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(rayfold_test_support PRIVATE
  RAYFOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RAYFOLD_BINARY_DIR="${PROJECT_BINARY_DIR}")

# The tiny compiled pack the player, cli and bench tests share (built once by rayfold-compile all).
add_library(rayfold_player_test_content STATIC test_content.cpp)
target_include_directories(rayfold_player_test_content PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rayfold_player_test_content PUBLIC rayfold_core rayfold_test_support nlohmann_json::nlohmann_json)

# Helpers more than one test folder compiles in (each lists the source, so a BARE test links
# only what it tests): gltf_writer.cpp (test scenes, with the Draco encoder), test_meshes.cpp,
# synthetic_matrix.cpp, synthetic_levels.cpp. vulkan_fixture.h is header-only.
