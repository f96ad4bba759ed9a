rayfold_add_test(test_capture SOURCES capture_check.cpp capture_test.cpp capture_wrap_test.cpp environment_capture_test.cpp
  forward_mapping_test.cpp ../support/test_meshes.cpp
  texture_inference_test.cpp ../support/test_scenes.cpp
  LABELS vulkan)
