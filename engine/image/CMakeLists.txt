add_library(rayfold_image INTERFACE)
