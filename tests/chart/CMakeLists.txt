rayfold_add_test(test_chart SOURCES chart_test.cpp LABELS vulkan)
