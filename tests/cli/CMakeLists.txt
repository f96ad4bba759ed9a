rayfold_add_test(test_cli SOURCES cli_test.cpp ../support/gltf_writer.cpp LABELS vulkan
  LIBS draco::draco nlohmann_json::nlohmann_json)
add_dependencies(test_cli rayfold-compile rayfold-play)

# Whole compile stages through the program: slower, so they carry their own label.
rayfold_add_test(test_render SOURCES render_test.cpp LABELS e2e LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_render rayfold-compile)
rayfold_add_test(test_infer SOURCES infer_test.cpp ../support/gltf_writer.cpp LABELS e2e
  LIBS draco::draco nlohmann_json::nlohmann_json)
add_dependencies(test_infer rayfold-compile)
rayfold_add_test(test_encode SOURCES encode_test.cpp LABELS e2e LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_encode rayfold-compile)
rayfold_add_test(test_report SOURCES report_test.cpp LABELS e2e LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_report rayfold-compile)
# The tiny demo space with its orbit as a camera animation: same diffuse groups, textures, size.
rayfold_add_test(test_camera_animation SOURCES camera_animation_test.cpp LABELS e2e
  LIBS rayfold_player_test_content nlohmann_json::nlohmann_json)
add_dependencies(test_camera_animation rayfold-compile)
rayfold_add_test(test_envmap SOURCES envmap_test.cpp ../support/gltf_writer.cpp LABELS e2e
  LIBS draco::draco nlohmann_json::nlohmann_json)
add_dependencies(test_envmap rayfold-compile)
