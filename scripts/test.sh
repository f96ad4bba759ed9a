#!/usr/bin/env bash
# Sets up, builds and runs the whole test suite (unit, lavapipe conformance, end to end), then
# the tests of the code that parses untrusted bytes (.rfpack, level codecs, glTF, Draco, space
# files) under AddressSanitizer. A test ctest reports as skipped fails the run unless it is on
# scripts/allowed-skips.txt (a GoogleTest suite whose set-up fails shows as skipped tests).
# Extra arguments go to ctest, e.g. `bash scripts/test.sh -L vulkan` or `-LE e2e`;
# RAYFOLD_SKIP_ASAN=1 skips the sanitizer configuration.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
# Every test runs on lavapipe with the validation layer on.
export RAYFOLD_DEVICE=cpu RAYFOLD_VALIDATION=1
mkdir -p build/test-logs
ctest --test-dir build --output-on-failure --parallel "$(nproc)" --timeout 900 "$@" | tee build/test-logs/ctest.log
bash scripts/check-skips.sh build/test-logs/ctest.log

if [ "${RAYFOLD_SKIP_ASAN:-0}" != 1 ]; then
  # Only the codec and scene test targets and the libraries they link are built here, to keep it short.
  generator=()
  command -v ninja >/dev/null && generator=(-G Ninja)
  if [ ! -f build-asan/CMakeCache.txt ]; then
    cmake -S . -B build-asan "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DRAYFOLD_SANITIZE=address -DRAYFOLD_WERROR=ON >/dev/null
  fi
  targets=(test_rfpack test_cube_atlas test_level_codec test_pyramid test_allocation test_texture_encoder test_scene)
  cmake --build build-asan --parallel "$(nproc)" --target "${targets[@]}"
  for target in "${targets[@]}"; do
    echo "AddressSanitizer: $target"
    ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 "build-asan/bin/$target" --gtest_brief=1
  done
fi
