# Gold layers, Cryptomatte, and `rayfold-compile import` on the shared Cycles renders; the
# alignment test rasterizes on the device, hence the vulkan label for the whole binary.
rayfold_add_test(test_import
  SOURCES gold_layers_test.cpp cryptomatte_test.cpp import_test.cpp
  LABELS vulkan
  LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_import rayfold-compile)

# `rayfold-compile render` of the Cycles sample against its Cycles frames (the light-unit
# convention of docs/layers.md): four 160x120 renders at 64 spp (about a minute), hence e2e.
rayfold_add_test(test_cycles_match
  SOURCES cycles_match_test.cpp
  LABELS e2e
  LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_cycles_match rayfold-compile)
