#!/usr/bin/env bash
# Runs the physics benchmark from $LSS_BUILD_DIR/bench/physics/: for 1, 18 and 251
# servos, one emulator physics tick vs a bare mj_step on the identical model, the
# median ratio (target <= 1.15 at 251) and the real-time headroom (target >= 4x).
#   LSS_BUILD_DIR=build-bench bench/physics/run.sh [--rounds N] [--sizes LIST]
set -euo pipefail
build=${LSS_BUILD_DIR:-$(cd "$(dirname "$0")/../.." && pwd)/build}
bin="$build/bench/physics/lss_bench_physics"
if [ ! -x "$bin" ]; then
  echo "physics: benchmark not built ($bin)" >&2
  exit 1
fi
exec "$bin" "$@"
