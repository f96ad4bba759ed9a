add_library(rayfold_gpu INTERFACE)
