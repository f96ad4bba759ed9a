rayfold_add_test(test_chart SOURCES chart_test.cpp ../support/test_meshes.cpp LABELS vulkan)
