add_library(rayfold_image STATIC
  color.cpp
  cryptomatte.cpp
  cube_map.cpp
  exr.cpp
  exr_mipmap.cpp
  metrics.cpp
  pixel_filter.cpp
  png.cpp)
target_link_libraries(rayfold_image
  PUBLIC rayfold_core glm::glm
  PRIVATE OpenEXR::OpenEXR PkgConfig::STB nlohmann_json::nlohmann_json)
