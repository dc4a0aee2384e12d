#!/usr/bin/env bash
# Builds lss-emu in Release and runs every benchmark area (bench/*/run.sh), printing
# each figure beside its target. docs/benchmarks.md records the results.
#   scripts/bench.sh [AREA...]     e.g. scripts/bench.sh protocol physics
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
"$top/scripts/setup.sh"
"$top/scripts/build.sh" "$top/build-bench" Release
export LSS_BUILD_DIR="$top/build-bench"
areas=("$@")
if [ ${#areas[@]} -eq 0 ]; then areas=(protocol physics daemon); fi
for a in "${areas[@]}"; do
  if [ -x "$top/bench/$a/run.sh" ]; then
    echo "== bench: $a =="
    "$top/bench/$a/run.sh"
  fi
done
