#!/usr/bin/env bash
# Sets up, builds and runs every test of lss-emu; exit status = the tests' status.
#   scripts/test.sh            normal build: unit + end-to-end tests, then the sanitizer leg
#   scripts/test.sh --quick    normal build only (no sanitizer leg)
#   scripts/test.sh --sanitize only the ASan+UBSan leg (unit tests)
#   scripts/test.sh --fuzz     only the fuzz leg (scripts/fuzz.sh --ci: seed 1, a fixed number of
#                              executions per target, the same inputs on every machine)
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
mode=${1:-all}
"$top/scripts/setup.sh"
jobs=$(nproc 2>/dev/null || echo 2)
status=0

if [ "$mode" = all ] || [ "$mode" = --quick ]; then
  echo "== build (RelWithDebInfo) =="
  "$top/scripts/build.sh" "$top/build" RelWithDebInfo
  echo "== tests =="
  # End-to-end tests measure wall-clock behaviour on a shared machine: one that fails is run once
  # more (a failure twice in a row fails the run; docs/reliability.md lists the load-sensitive ones).
  (cd "$top/build" && ctest --output-on-failure -j "$jobs" --timeout 300 --repeat until-pass:2) || status=1
fi

if [ "$mode" = all ] || [ "$mode" = --sanitize ]; then
  echo "== build (ASan + UBSan, unit tests) =="
  "$top/scripts/build.sh" "$top/build-asan" Debug -DLSS_SANITIZE=ON -DLSS_UNIT_ONLY=ON -DLSS_BUILD_BENCH=OFF
  echo "== unit tests under sanitizers =="
  (cd "$top/build-asan" && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
     ctest --output-on-failure -j "$jobs" -L unit --timeout 600) || status=1
fi

if [ "$mode" = all ] || [ "$mode" = --fuzz ]; then
  echo "== fuzz (libFuzzer, ASan + UBSan, fixed seed and length) =="
  "$top/scripts/fuzz.sh" --ci || status=1
fi

exit $status
