rayfold_add_test(test_capture SOURCES capture_test.cpp capture_wrap_test.cpp forward_mapping_test.cpp LABELS vulkan)
