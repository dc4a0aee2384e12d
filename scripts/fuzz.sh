#!/usr/bin/env bash
# Builds the fuzz targets of fuzz/ with clang 14's libFuzzer under ASan+UBSan
# (own build directory: build-fuzz, which also holds the unit tests of the sanitizer
# leg of scripts/test.sh: one clang tree for both) and runs each from the seed corpus
# (transcripts, docs' TOML examples) plus fuzz/regressions/<target>/. Fails on
# any finding: a crash, a broken invariant, a leak, a timeout or running out of
# memory. Prints executions per second and the total of each. Findings are kept
# under build-fuzz/findings/<target>/ (replay one: build-fuzz/fuzz/fuzz_<target> FILE).
#   scripts/fuzz.sh [SECONDS]   a campaign: random seed, SECONDS (default 20) per target,
#                               the corpus kept in build-fuzz/corpus/<target>/ and grown run to run
#   scripts/fuzz.sh --ci        the test suite's leg: seed 1, a fixed number of executions per
#                               target, a fresh corpus: the same inputs on every machine, so a
#                               commit that passes here passes in CI (about 1 min on 2 cores
#                               once built); the targets run 2 at a time
#   scripts/fuzz.sh --build     only configure and build all of build-fuzz (fuzz targets and
#                               unit tests; scripts/test.sh's sanitizer leg), run nothing
#   LSS_FUZZ_JOBS=N             targets run in parallel (default 1; --ci: the number of CPUs)
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-fuzz
ci=0
build_only=0
seconds=20
if [ "${1:-}" = --ci ]; then ci=1; elif [ "${1:-}" = --build ]; then build_only=1;
elif [ -n "${1:-}" ]; then seconds="$1"; fi
# Each target is its own process with its own seed: running them side by side changes no input.
jobs="${LSS_FUZZ_JOBS:-$([ "$ci" = 1 ] && (nproc 2>/dev/null || echo 2) || echo 1)}"
# --ci executions per target: about 30 s each at the rates of docs/reliability.md.
declare -A ci_runs=([parser]=600000 [bus]=50000 [front_ends]=50000 [rfc2217]=200000)

scripts/setup.sh
# The libraries at the fuzz build's -O2 (the tests' own code at -O0: tests/CMakeLists.txt); the
# unit tests registered one CTest test per executable (a process per case costs ~0.1 s under ASan).
CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DLSS_FUZZ=ON \
  -DLSS_BUILD_BENCH=OFF -DLSS_UNIT_ONLY=ON -DLSS_UNIT_TEST_PER_BINARY=ON >/dev/null
targets=(front_ends bus parser rfc2217)  # the longest --ci run first: 2 at a time end together
if [ "$build_only" = 1 ]; then
  exec cmake --build "$build" -j "$(nproc 2>/dev/null || echo 2)"
fi
cmake --build "$build" -j2 --target "${targets[@]/#/fuzz_}" fuzz_seeds

run_one() {
  local t="$1" corpus="$build/corpus/$t" findings="$build/findings/$t" log="$build/fuzz-$t.log"
  local limit wrap=()
  if [ "$ci" = 1 ]; then
    corpus="$build/corpus-ci/$t"
    rm -rf "$corpus"
    # No corpus reloads (timed) and no address randomisation: libFuzzer's comparison tracing
    # records pointer values, so with ASLR the same seed takes another path after a while.
    limit=(-seed=1 -runs="${ci_runs[$t]}" -reload=0)
    if setarch "$(uname -m)" -R true 2>/dev/null; then wrap=(setarch "$(uname -m)" -R); fi
  else
    # A campaign keeps the memory ASan's allocator holds instead of handing it back to the kernel
    # every second and faulting it in again (libFuzzer purges once RSS is over half its limit):
    # the same checks, about 2 x the inputs a second on a grown corpus (docs/reliability.md).
    limit=(-max_total_time="$seconds" -purge_allocator_interval=-1)
    wrap=(env ASAN_OPTIONS="${ASAN_OPTIONS:-allocator_release_to_os_interval_ms=-1}")
  fi
  rm -rf "$findings"  # a finding of an earlier run is in its log; this run reports its own
  mkdir -p "$corpus" "$findings"
  cp -n "$build/fuzz/seeds/$t/"* "$corpus/" 2>/dev/null || true
  cp -n fuzz/regressions/"$t"/* "$corpus/" 2>/dev/null || true
  local status=0 start=$SECONDS
  "${wrap[@]}" "$build/fuzz/fuzz_$t" "${limit[@]}" -rss_limit_mb=1024 -malloc_limit_mb=512 -timeout=10 \
    -print_final_stats=1 -artifact_prefix="$findings/" "$corpus" >"$log" 2>&1 || status=$?
  local runs rate
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  if [ "$status" -ne 0 ] || ls "$findings"/* >/dev/null 2>&1; then
    echo "fuzz_$t: FINDING (exit $status) after ${runs:-?} executions; see $log and $findings/" >&2
    tail -30 "$log" >&2
    return 1
  fi
  local how=""
  # (|| true: a target runs in the background, where set -e would end it on the test's status)
  [ "$ci" = 1 ] && how=", seed 1$([ ${#wrap[@]} -eq 0 ] && echo ' (ASLR on: not reproducible here)' || true)"
  echo "fuzz_$t: ${runs} executions in $((SECONDS - start)) s (${rate} exec/s${how}), no finding"
}

failed=0
running=0
for t in "${targets[@]}"; do
  if [ "$running" -ge "$jobs" ]; then wait -n || failed=1; running=$((running - 1)); fi
  run_one "$t" &
  running=$((running + 1))
done
while [ "$running" -gt 0 ]; do wait -n || failed=1; running=$((running - 1)); done
exit "$failed"
