# tests/bench: filled in by its owner

# rayfold-bench-solve: the texture solver's product bandwidth and CG iterations.
add_executable(rayfold-bench-solve solve_bench.cpp ../support/synthetic_matrix.cpp)
target_link_libraries(rayfold-bench-solve PRIVATE rayfold_engine nlohmann_json::nlohmann_json)
add_dependencies(rayfold-bench-solve rayfold_shaders)

# rayfold-bench-trace: the gold renderer's rays/s/core next to Embree's bare primary-ray loop,
# and its noise. Embree is linked directly for the bare loop.
add_executable(rayfold-bench-trace trace_bench.cpp)
target_link_libraries(rayfold-bench-trace PRIVATE rayfold_trace embree nlohmann_json::nlohmann_json)
# Its smoke run at a tiny size is a test (docs/design.md, "Figures").
rayfold_add_test(test_bench_trace SOURCES trace_bench_smoke_test.cpp LABELS e2e LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_bench_trace rayfold-bench-trace)

# rayfold-bench-infer: PSNR of least squares vs. the baselines and capture + solve time vs. the
# gold render, through rayfold-compile itself. Its smoke run (a tiny space) is a test.
add_executable(rayfold-bench-infer infer_bench.cpp)
target_link_libraries(rayfold-bench-infer PRIVATE rayfold_core nlohmann_json::nlohmann_json)
add_dependencies(rayfold-bench-infer rayfold-compile)
rayfold_add_test(test_bench_infer SOURCES infer_bench_smoke_test.cpp LABELS e2e LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_bench_infer rayfold-bench-infer)

# rayfold-bench-codec: rate–distortion curves of the level codecs and their single-thread encode,
# entropy decode and dequantize + inverse DCT throughput. Its smoke run (tiny images) is a test.
add_executable(rayfold-bench-codec codec_bench.cpp ../support/synthetic_levels.cpp)
target_include_directories(rayfold-bench-codec PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(rayfold-bench-codec PRIVATE rayfold_codec rayfold_core nlohmann_json::nlohmann_json)
rayfold_add_test(test_bench_codec SOURCES codec_bench_smoke_test.cpp LABELS e2e LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_bench_codec rayfold-bench-codec)

# rayfold-bench-encode: PSNR of frames played from the .rfpack vs. gold at target ratios, for both
# level codecs, uniform vs. adaptive pyramids, combined vs. separate layers, and the same gold
# frames coded as video (x265, SVT-AV1 via ffmpeg) at equal bytes. Its smoke run is a test.
add_executable(rayfold-bench-encode encode_bench.cpp)
target_link_libraries(rayfold-bench-encode PRIVATE rayfold_engine nlohmann_json::nlohmann_json)
add_dependencies(rayfold-bench-encode rayfold-compile)
rayfold_add_test(test_bench_encode SOURCES encode_bench_smoke_test.cpp LABELS e2e LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_bench_encode rayfold-bench-encode)

# rayfold-bench-play: playback frame times on diagonal trajectories (cold cache) vs. drawing
# pre-decoded textures, per stage. Its smoke run on the tiny player test pack is a test.
add_executable(rayfold-bench-play play_bench.cpp)
target_link_libraries(rayfold-bench-play PRIVATE rayfold_player)
rayfold_add_test(test_bench_play SOURCES play_bench_smoke_test.cpp LABELS e2e LIBS rayfold_player_test_content nlohmann_json::nlohmann_json)
add_dependencies(test_bench_play rayfold-bench-play rayfold-compile)

# rayfold-bench-envmap: a reflector's pixels against fresh gold renders on, between and above the
# sampled views, layered maps vs. a single map vs. textures vs. a static parallax-corrected probe.
add_executable(rayfold-bench-envmap envmap_bench.cpp)
target_include_directories(rayfold-bench-envmap PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(rayfold-bench-envmap PRIVATE rayfold_engine rayfold_codec_raster nlohmann_json::nlohmann_json)
add_dependencies(rayfold-bench-envmap rayfold-compile)
rayfold_add_test(test_bench_envmap SOURCES envmap_bench_smoke_test.cpp LABELS e2e LIBS nlohmann_json::nlohmann_json)
add_dependencies(test_bench_envmap rayfold-bench-envmap)
