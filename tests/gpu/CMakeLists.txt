rayfold_add_test(test_gpu SOURCES context_test.cpp raster_test.cpp LABELS vulkan LIBS rayfold_shader_constants)
