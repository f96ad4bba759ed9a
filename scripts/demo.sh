#!/usr/bin/env bash
# The main job on the bundled demo: set up, build, then run what the compiler has so far,
# headlessly: a Vulkan raster preview of the demo scene at samples along the diagonal of its
# parameter space (frames + preview.json), the gold-standard render of the two ends of that
# diagonal (layered EXRs + report.json), and on the small demo space the gold render and texture
# inference of one diffuse group (four viewpoints at one light position: textures, charts and
# the inference figures in its report.json). Playback joins when the player lands.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
out=out/demo
mkdir -p "$out"
build/bin/rayfold-compile space assets/demo/space.json
# The diagonal (view i·9, light i) of the 64 × 8 space: both parameters move together.
build/bin/rayfold-compile preview assets/demo/space.json --out "$out" --samples 0,73,146,219,292,365,438,511
# 16 samples per pixel keeps the demo under a minute; the space asks for 64.
build/bin/rayfold-compile render assets/demo/space.json --work "$out/work" --samples 0,511 --spp 16
# Texture inference needs every viewpoint of a diffuse group rendered first.
build/bin/rayfold-compile render assets/demo/space-small.json --work "$out/small" --samples 0-3
build/bin/rayfold-compile infer assets/demo/space-small.json --work "$out/small" --samples 0-3
echo "demo: preview frames and preview.json in $out/, gold layers and report.json in $out/work/,"
echo "      inferred textures, charts and report.json in $out/small/"
