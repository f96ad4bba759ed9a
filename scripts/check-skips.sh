#!/usr/bin/env bash
# Reads ctest's output (the file given) and fails when a test it reports as skipped is not on
# scripts/allowed-skips.txt; prints one line per reason for the allowed skips.
# Usage: bash scripts/check-skips.sh CTEST_LOG
set -euo pipefail
log="$1"
allow_file="$(dirname "$0")/allowed-skips.txt"

# ctest lists them after "The following tests did not run:" as "\t 12 - Suite.Name (Skipped)".
mapfile -t skipped < <(sed -n 's/^[[:space:]]*[0-9][0-9]* - \(.*\) (Skipped)$/\1/p' "$log")

patterns=() reasons=()
while IFS= read -r line; do
  pattern="${line%%#*}"
  pattern="${pattern//[[:space:]]/}"
  [ -z "$pattern" ] && continue
  reason=""
  [[ "$line" == *"#"* ]] && reason="${line#*#}" && reason="${reason# }"
  patterns+=("$pattern")
  reasons+=("$reason")
done <"$allow_file"

unlisted=()
declare -A by_reason=()
for name in "${skipped[@]}"; do
  allowed=""
  for i in "${!patterns[@]}"; do
    # shellcheck disable=SC2053  # the pattern is a glob on purpose
    if [[ "$name" == ${patterns[$i]} ]]; then allowed="${reasons[$i]}"; break; fi
  done
  if [ -n "$allowed" ]; then by_reason["$allowed"]+=" $name"; else unlisted+=("$name"); fi
done

for reason in "${!by_reason[@]}"; do
  read -r -a names <<<"${by_reason[$reason]}"
  echo "test.sh: ${#names[@]} test(s) skipped, allowed since ${reason}:${by_reason[$reason]}"
done
if [ ${#unlisted[@]} -gt 0 ]; then
  echo "test.sh: error: ${#unlisted[@]} skipped test(s) not on scripts/allowed-skips.txt (a failing suite set-up shows as skips):" >&2
  printf '  %s\n' "${unlisted[@]}" >&2
  exit 1
fi
