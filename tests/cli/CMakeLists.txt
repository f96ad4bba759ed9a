rayfold_add_test(test_cli SOURCES cli_test.cpp ../scene/gltf_writer.cpp LABELS vulkan
  LIBS draco::draco nlohmann_json::nlohmann_json)
add_dependencies(test_cli rayfold-compile rayfold-play)
