# Codec tests: level codecs, Laplacian pyramid, storage allocation, .rfpack.
rayfold_add_test(test_rfpack SOURCES rfpack_test.cpp)
rayfold_add_test(test_pyramid SOURCES pyramid_test.cpp)
rayfold_add_test(test_level_codec SOURCES level_codec_test.cpp)
rayfold_add_test(test_allocation SOURCES allocation_test.cpp)
