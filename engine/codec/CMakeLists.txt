pkg_check_modules(OPENJPEG REQUIRED IMPORTED_TARGET libopenjp2)

add_library(rayfold_codec STATIC
  content.cpp
  level_image.cpp
  rfpack.cpp)
target_link_libraries(rayfold_codec PUBLIC rayfold_infer rayfold_gpu rayfold_scene rayfold_image rayfold_core
                      PRIVATE PkgConfig::OPENJPEG PkgConfig::XXHASH)
