add_library(rayfold_scene INTERFACE)
