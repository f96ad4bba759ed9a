#!/usr/bin/env bash
# Sets up, builds and runs the whole test suite (unit, lavapipe conformance, end to end).
# Extra arguments go to ctest, e.g. `bash scripts/test.sh -L vulkan` or `-LE e2e`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
# Every test runs on lavapipe with the validation layer on.
export RAYFOLD_DEVICE=cpu RAYFOLD_VALIDATION=1
ctest --test-dir build --output-on-failure --parallel "$(nproc)" --timeout 900 "$@"
