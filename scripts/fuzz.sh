#!/usr/bin/env bash
# Builds the fuzz targets of fuzz/ with clang 14's libFuzzer under ASan+UBSan
# (own build directory: build-fuzz) and runs each for SECONDS (default 20) from
# the seed corpus (transcripts, docs' TOML examples). Fails on any finding:
# a crash, a broken invariant, a leak, a timeout or running out of memory.
# Prints executions per second and the total of each. Findings are kept under
# build-fuzz/findings/<target>/ (replay one: build-fuzz/fuzz_<target> FILE).
#   scripts/fuzz.sh [SECONDS]      LSS_FUZZ_JOBS=N: targets run in parallel (default 1)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-20}"
build=build-fuzz
jobs="${LSS_FUZZ_JOBS:-1}"

scripts/setup.sh
CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLSS_FUZZ=ON \
  -DLSS_BUILD_BENCH=OFF -DLSS_UNIT_ONLY=ON >/dev/null
targets=(parser bus front_ends)
cmake --build "$build" -j2 --target "${targets[@]/#/fuzz_}" fuzz_seeds

run_one() {
  local t="$1" corpus="$build/corpus/$t" findings="$build/findings/$t" log="$build/fuzz-$t.log"
  mkdir -p "$corpus" "$findings"
  cp -n "$build/fuzz/seeds/$t/"* "$corpus/" 2>/dev/null || true
  local status=0
  "$build/fuzz/fuzz_$t" -max_total_time="$seconds" -rss_limit_mb=1024 -malloc_limit_mb=512 -timeout=10 \
    -print_final_stats=1 -artifact_prefix="$findings/" "$corpus" >"$log" 2>&1 || status=$?
  local runs rate
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  if [ "$status" -ne 0 ] || ls "$findings"/* >/dev/null 2>&1; then
    echo "fuzz_$t: FINDING (exit $status) after ${runs:-?} executions; see $log and $findings/" >&2
    tail -30 "$log" >&2
    return 1
  fi
  echo "fuzz_$t: ${runs} executions in ${seconds} s (${rate} exec/s), no finding"
}

failed=0
if [ "$jobs" -gt 1 ]; then
  pids=()
  for t in "${targets[@]}"; do run_one "$t" & pids+=($!); done
  for p in "${pids[@]}"; do wait "$p" || failed=1; done
else
  for t in "${targets[@]}"; do run_one "$t" || failed=1; done
fi
exit "$failed"
