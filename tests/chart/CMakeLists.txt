rayfold_add_test(test_chart SOURCES chart_test.cpp ../infer/test_meshes.cpp LABELS vulkan)
