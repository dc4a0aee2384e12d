#!/usr/bin/env bash
# Configures and builds lss-emu into a build directory.
#   scripts/build.sh [BUILD_DIR] [BUILD_TYPE] [extra cmake args...]
# LSS_BUILD_TARGET=lss-emu builds only that target (scripts/run.sh).
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
dir=${1:-$top/build}
type=${2:-RelWithDebInfo}
shift $(( $# > 2 ? 2 : $# ))
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S "$top" -B "$dir" -DCMAKE_BUILD_TYPE="$type" "$@" >/dev/null
cmake --build "$dir" -j "$jobs" ${LSS_BUILD_TARGET:+--target "$LSS_BUILD_TARGET"}
