rayfold_add_test(test_core SOURCES error_test.cpp file_io_test.cpp hash_test.cpp progress_test.cpp thread_pool_test.cpp)
