#!/usr/bin/env bash
# Sets up, builds and runs every test of lss-emu; exit status = the tests' status.
#   scripts/test.sh            normal build: unit + end-to-end tests, then the sanitizer leg
#   scripts/test.sh --quick    normal build only (no sanitizer leg)
#   scripts/test.sh --sanitize only the ASan+UBSan leg (unit tests, in build-fuzz: clang, the
#                              tree the fuzz leg uses too)
#   scripts/test.sh --fuzz     only the fuzz leg (scripts/fuzz.sh --ci: seed 1, a fixed number of
#                              executions per target, the same inputs on every machine)
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
mode=${1:-all}
# Each leg's wall time, printed at the end (docs/benchmarks.md records a fresh clone's figures).
legs=()
leg_name="setup (apt-get)"
leg_t0=$SECONDS
leg() {
  legs+=("$(printf '%5d s  %s' $((SECONDS - leg_t0)) "$leg_name")")
  leg_name=$1
  leg_t0=$SECONDS
  [ -z "$1" ] || echo "== $1 =="
}
"$top/scripts/setup.sh"
jobs=$(nproc 2>/dev/null || echo 2)
status=0

if [ "$mode" = all ] || [ "$mode" = --quick ]; then
  leg "build (RelWithDebInfo)"
  "$top/scripts/build.sh" "$top/build" RelWithDebInfo
  leg "tests"
  # End-to-end tests measure wall-clock behaviour on a shared machine: one that fails is run once
  # more (a failure twice in a row fails the run; docs/reliability.md lists the load-sensitive ones).
  (cd "$top/build" && ctest --output-on-failure -j "$jobs" --timeout 300 --repeat until-pass:2) || status=1
fi

if [ "$mode" = all ] || [ "$mode" = --sanitize ]; then
  leg "build (clang, ASan + UBSan: unit tests and fuzz targets)"
  "$top/scripts/fuzz.sh" --build
  leg "unit tests under sanitizers"
  (cd "$top/build-fuzz" && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
     ctest --output-on-failure -j "$jobs" -L unit --timeout 600) || status=1
fi

if [ "$mode" = all ] || [ "$mode" = --fuzz ]; then
  leg "fuzz (libFuzzer, ASan + UBSan, fixed seed and length; built by the leg before in a full run)"
  "$top/scripts/fuzz.sh" --ci || status=1
fi

leg ""
printf 'leg times:\n'
printf '  %s\n' "${legs[@]}"
printf '  %5d s  total\n' "$SECONDS"
exit $status
