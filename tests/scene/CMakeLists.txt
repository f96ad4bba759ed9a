# Scene loading (plain and Draco glTF, the Cycles sample), animation, cameras, parameter spaces,
# environment-map impostors.
# tests/support/gltf_writer builds test scenes (with the Draco encoder), so the tests need no
# binary fixtures.
# BARE (only the scene library and what it links), so scripts/test.sh also runs them under
# AddressSanitizer: they parse untrusted glTF and Draco bytes.
rayfold_add_test(test_scene
  SOURCES animation_test.cpp draco_robustness_test.cpp glb_packing_test.cpp gltf_test.cpp impostor_test.cpp
    parameter_space_test.cpp viewpoint_test.cpp ../support/gltf_writer.cpp
  LIBS rayfold_scene rayfold_tinygltf draco::draco nlohmann_json::nlohmann_json BARE)
