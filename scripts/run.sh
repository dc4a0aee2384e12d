#!/usr/bin/env bash
# Sets up, builds (Release) if needed, and starts the emulator with the embedded
# default bus (six LSS-ST1 servos, IDs 0-5, on /tmp/ttyLSS0). Extra arguments go
# to lss-emu, e.g. scripts/run.sh --servos 1-3 --tcp 127.0.0.1:0
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
"$top/scripts/setup.sh"
# The build's progress (cmake's own lines, one per step) goes to stderr, so stdout stays READY's.
echo "run.sh: building $top/build-release/lss-emu (the first time takes minutes)" >&2
LSS_BUILD_TARGET=lss-emu "$top/scripts/build.sh" "$top/build-release" Release -DLSS_BUILD_BENCH=OFF >&2
exec "$top/build-release/lss-emu" "$@"
