# One static library per subsystem, each linking only the ones above it:
# core → image → scene → gpu → trace/infer → codec (docs/design.md, "Layering").
add_subdirectory(core)
add_subdirectory(image)
add_subdirectory(scene)
add_subdirectory(gpu)
add_subdirectory(trace)
add_subdirectory(infer)
add_subdirectory(codec)

# The umbrella that programs and tests link.
add_library(rayfold_engine INTERFACE)
target_link_libraries(rayfold_engine INTERFACE rayfold_core rayfold_image rayfold_scene rayfold_gpu rayfold_trace rayfold_infer rayfold_codec rayfold_codec_raster)
