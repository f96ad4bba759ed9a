# Codec tests: level codecs, Laplacian pyramid, storage allocation, .rfpack. They need no device
# and link only the codec, so scripts/test.sh also runs them under AddressSanitizer.
rayfold_add_test(test_rfpack SOURCES rfpack_test.cpp LIBS rayfold_codec BARE)
rayfold_add_test(test_pyramid SOURCES pyramid_test.cpp LIBS rayfold_codec BARE)
rayfold_add_test(test_level_codec SOURCES level_codec_test.cpp ../support/synthetic_levels.cpp LIBS rayfold_codec BARE)
rayfold_add_test(test_allocation SOURCES allocation_test.cpp LIBS rayfold_codec BARE)
rayfold_add_test(test_texture_encoder SOURCES texture_encoder_test.cpp ../support/synthetic_levels.cpp LIBS rayfold_codec BARE)
rayfold_add_test(test_cube_atlas SOURCES cube_atlas_test.cpp LIBS rayfold_codec BARE)
