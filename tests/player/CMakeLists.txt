# The window front end on a virtual X server (xvfb-run, installed by scripts/setup.sh): the
# presented frame matches the headless one; damaged packs and missing displays fail in one line.
rayfold_add_test(test_player_window SOURCES window_test.cpp LABELS e2e LIBS rayfold_player_test_content)
add_dependencies(test_player_window rayfold-play rayfold-compile)

rayfold_add_test(test_trajectory SOURCES trajectory_test.cpp LIBS rayfold_player)
# The window's navigation without a display: plain state fed keys, drags and time.
rayfold_add_test(test_navigation SOURCES navigation_test.cpp LIBS rayfold_player)
rayfold_add_test(test_player SOURCES player_test.cpp LABELS vulkan LIBS rayfold_player rayfold_player_test_content)
rayfold_add_test(test_level_cache SOURCES level_cache_test.cpp LABELS vulkan LIBS rayfold_player)
rayfold_add_test(test_play_cli SOURCES play_cli_test.cpp LABELS e2e LIBS rayfold_player rayfold_player_test_content)
# They run the programs (the test pack is built by rayfold-compile).
add_dependencies(test_player rayfold-compile)
add_dependencies(test_play_cli rayfold-play rayfold-compile)

# A user's own scene end to end: .gltf with side-car or embedded files, an object that leaves
# the frame for part of its block (rayfold-compile all, inspect, rayfold-play).
rayfold_add_test(test_real_scene SOURCES real_scene_test.cpp ../support/gltf_writer.cpp LABELS e2e
  LIBS rayfold_player draco::draco nlohmann_json::nlohmann_json)
add_dependencies(test_real_scene rayfold-compile rayfold-play)
