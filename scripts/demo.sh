#!/usr/bin/env bash
# The main job on the bundled demo: set up, build, then run it headlessly.
# Today that is a Vulkan raster preview of the demo scene at samples along the diagonal of its
# parameter space (frames + preview.json in out/demo/); it grows into compile + play as the
# compiler and player stages land.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
out=out/demo
mkdir -p "$out"
build/bin/rayfold-compile space assets/demo/space.json
# The diagonal (view i·9, light i) of the 64 × 8 space: both parameters move together.
build/bin/rayfold-compile preview assets/demo/space.json --out "$out" --samples 0,73,146,219,292,365,438,511
echo "demo: frames and preview.json in $out/"
