rayfold_add_test(test_image
  SOURCES color_test.cpp metrics_test.cpp png_test.cpp exr_test.cpp exr_mipmap_test.cpp cycles_exr_test.cpp
  # OpenEXR and stb directly: to craft files our writers never make (HALF, offset windows, grey PNG, JPEG).
  LIBS OpenEXR::OpenEXR PkgConfig::STB nlohmann_json::nlohmann_json)
