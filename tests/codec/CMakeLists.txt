# Codec tests: level codecs, Laplacian pyramid, storage allocation, .rfpack.
rayfold_add_test(test_rfpack SOURCES rfpack_test.cpp)
