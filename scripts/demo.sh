#!/usr/bin/env bash
# The main job on the bundled demo, headlessly: set up, build, compile the demo space (gold
# render, texture inference, compression) into packs at several compression ratios, play each
# pack along the diagonal of its parameter space with rayfold-play, and write one HTML report of
# the played frames against the gold frames (PSNR, timing, sizes, PSNR against ratio).
#
#   bash scripts/demo.sh           the small space: 160×120, 8 views × 4 light positions (minutes)
#   bash scripts/demo.sh --full    assets/demo/space.json: 640×480, 64 × 8 samples (hours on CPUs)
#
# Render and infer resume, so a second run only encodes, plays and reports again.
set -euo pipefail
cd "$(dirname "$0")/.."
space=assets/demo/space-small.json
variant=small
case "${1:-}" in
  "") ;;
  --full) space=assets/demo/space.json variant=full ;;
  *) echo "usage: bash scripts/demo.sh [--full]" >&2; exit 64 ;;
esac
bash scripts/setup.sh
bash scripts/build.sh
start=$SECONDS
out=out/demo
work=$out/work-$variant
ratios=(96 192 384)
mkdir -p "$out"
compile=build/bin/rayfold-compile
play=build/bin/rayfold-play

# One frame per sample of the longest dimension, so every frame along the diagonal is a new sample.
frames=$(grep -o '"samples": *[0-9]*' "$space" | grep -o '[0-9]*$' | sort -n | tail -1)

# The first pack through every stage (the work directory keeps the gold renders and the
# inferred textures), the others from the same textures at higher ratios. The report measures
# what the player shows, so only the first encode also rasterizes its own evaluation.
$compile all "$space" --work "$work" --ratio "${ratios[0]}" -o "$out/content-${ratios[0]}.rfpack"
for r in "${ratios[@]:1}"; do
  $compile encode "$space" --work "$work" --ratio "$r" -o "$out/content-$r.rfpack" --no-evaluate
done

plays=()
for r in "${ratios[@]}"; do
  rm -rf "$out/play-$r"
  $play "$out/content-$r.rfpack" --headless --trajectory diagonal --frames "$frames" --out "$out/play-$r"
  plays+=(--play "$out/play-$r")
done
$compile report "$space" --work "$work" "${plays[@]}" -o "$out/report.html"

echo "demo ($variant space, $((SECONDS - start)) s after the build):"
echo "  packs            $out/content-{$(IFS=,; echo "${ratios[*]}")}.rfpack"
echo "  played frames    $out/play-<ratio>/frame-NNNN.png, timing in $out/play-<ratio>/timing.json"
echo "  report           $out/report.html (gold vs played frames, PSNR, timing, sizes, PSNR against ratio)"
echo "  work directory   $work (gold renders, inferred textures, charts, report.json)"
