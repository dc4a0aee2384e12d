#!/usr/bin/env bash
# Daemon benchmark: pty round trip (--timing fast) vs a plain pty echo loop,
# added delay in --timing real with 251 servos and physics, round trips/s,
# idle CPU (251 servos) vs bare MuJoCo stepping, exec->READY time, RSS.
#   LSS_BUILD_DIR=build-bench bench/daemon/run.sh [--quick]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${LSS_BUILD_DIR:-$here/../../build}
if [ ! -x "$build/lss-emu" ]; then
  echo "daemon: lss-emu not built ($build/lss-emu)" >&2
  exit 1
fi
exec /usr/bin/python3 "$here/bench_daemon.py" --build "$build" "$@"
