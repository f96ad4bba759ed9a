pkg_check_modules(OPENJPEG REQUIRED IMPORTED_TARGET libopenjp2)

add_library(rayfold_codec STATIC
  content.cpp
  content_raster.cpp
  dct_codec.cpp
  laplacian_pyramid.cpp
  level_codec.cpp
  level_image.cpp
  storage_allocation.cpp
  texture_decoder.cpp
  texture_encoder.cpp
  range_coder.cpp
  rfpack.cpp
  wavelet_codec.cpp)
target_link_libraries(rayfold_codec PUBLIC rayfold_infer rayfold_gpu rayfold_scene rayfold_image rayfold_core
                      PRIVATE PkgConfig::OPENJPEG PkgConfig::XXHASH)
