# The codec proper needs only core and image, so the sanitizer build of the tests of what parses
# untrusted bytes (.rfpack, level streams) stays small and free of Vulkan.
pkg_check_modules(OPENJPEG REQUIRED IMPORTED_TARGET libopenjp2)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

add_library(rayfold_codec STATIC
  content.cpp
  cube_atlas.cpp
  dct_codec.cpp
  laplacian_pyramid.cpp
  level_codec.cpp
  level_image.cpp
  range_coder.cpp
  rfpack.cpp
  storage_allocation.cpp
  texture_decoder.cpp
  texture_encoder.cpp
  wavelet_codec.cpp)
target_link_libraries(rayfold_codec PUBLIC rayfold_image rayfold_core
                      PRIVATE PkgConfig::OPENJPEG PkgConfig::XXHASH PkgConfig::ZSTD)

# The reference raster draws with the gpu object raster, so it stays a library of its own: folded
# into rayfold_codec it would bring Vulkan into that sanitizer build.
add_library(rayfold_codec_raster STATIC content_raster.cpp)
target_link_libraries(rayfold_codec_raster PUBLIC rayfold_codec rayfold_gpu)
