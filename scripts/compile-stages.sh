#!/usr/bin/env bash
# Compiles a space end to end, one stage at a time, and prints each stage's wall time: the
# figure docs/benchmarks.md records for tests/bench/spaces/demo-320.json.
#
#   bash scripts/compile-stages.sh SPACE WORK [RATIO]      (built binaries in build/bin)
#
# Render and infer resume from WORK; remove it for a cold run. Infer skips the baselines (forward
# mapping, ray-traced textures): they measure inference, they are not part of compiling. The
# encode evaluates its pack.
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: bash scripts/compile-stages.sh SPACE WORK [RATIO]" >&2; exit 64; }
space=$1 work=$2 ratio=${3:-192}
compile=${RAYFOLD_COMPILE:-build/bin/rayfold-compile}
mkdir -p "$work"
times=()
stage() {
  local name=$1 start=$SECONDS
  shift
  "$compile" "$@"
  times+=("$name $((SECONDS - start)) s")
}
total=$SECONDS
stage render render "$space" --work "$work"
stage infer infer "$space" --work "$work" --no-baselines
stage encode encode "$space" --work "$work" --ratio "$ratio" -o "$work/content-$ratio.rfpack"
echo "stages of $space ($(nproc) cores):"
printf '  %s\n' "${times[@]}" "total $((SECONDS - total)) s"
