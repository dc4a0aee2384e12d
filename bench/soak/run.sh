#!/usr/bin/env bash
# Soak benchmark (not a CI test): 251 servos in real timing at 921600 baud, a host
# loop querying QD/QC round-robin over the pty (or TCP), faults coming and going through the
# control API, the API polled; beside an idle lss-emu (same options, no host, no
# faults) as the baseline, and a plain pty echo (the machine's own pty noise). Prints RSS,
# fds, late ticks and missed replies per minute.
#   [LSS_BUILD_DIR=build-release] bench/soak/run.sh [MINUTES] [--link pty|tcp] [--pin]   (default 10, pty)
#   --pin: the daemons on one CPU, the host side on another (docs/reliability.md, "Soak")
# Build: LSS_BUILD_TARGET=lss-emu scripts/build.sh build-release Release -DLSS_BUILD_BENCH=OFF
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
top=$here/../..
build=${LSS_BUILD_DIR:-}
if [ -z "$build" ]; then
  build=$top/build
  [ -x "$top/build-release/lss-emu" ] && build=$top/build-release
fi
if [ ! -x "$build/lss-emu" ]; then
  echo "soak: lss-emu not built ($build/lss-emu)" >&2
  exit 1
fi
minutes=10
if [ $# -gt 0 ] && [ "${1#--}" = "$1" ]; then minutes=$1; shift; fi
exec /usr/bin/python3 "$here/soak.py" --binary "$build/lss-emu" --minutes "$minutes" "$@"
