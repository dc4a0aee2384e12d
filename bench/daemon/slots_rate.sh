#!/usr/bin/env bash
# How fast a broadcast-slots control loop can go (issue 26): 18 servos (IDs 11-13 ... 61-63) at
# 921600 through lss-emu's pty, each period the broadcast state request #254QD0QC0QS, a wait for
# the 54th reply, one line of D moves, next. The program is tests/e2e/slots_loop.cpp (also the
# e2e test e2e_broadcast_slots); it prints the loop rate beside the wire model's period.
#   bench/daemon/slots_rate.sh [PERIODS]        (LSS_BUILD_DIR: the build directory, default build)
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
build=${LSS_BUILD_DIR:-$top/build}
"$build/tests/e2e/lss_slots_loop" --lss-emu "$build/lss-emu" --bench "${1:-1000}"
