#!/usr/bin/env bash
# Runs the protocol benchmark from $LSS_BUILD_DIR/bench/protocol/ and prints
#   protocol: N frames/s (target >= 2,000,000)
set -euo pipefail
build=${LSS_BUILD_DIR:-$(cd "$(dirname "$0")/../.." && pwd)/build}
bin="$build/bench/protocol/lss_bench_protocol"
if [ ! -x "$bin" ]; then
  echo "protocol: benchmark not built ($bin)" >&2
  exit 1
fi
json=$("$bin" --benchmark_filter=BM_ParseMix --benchmark_min_time=0.5 --benchmark_format=json 2>/dev/null)
rate=$(printf '%s' "$json" | /usr/bin/python3 -c '
import json, sys
d = json.load(sys.stdin)
rate = next(b["frames_per_s"] for b in d["benchmarks"] if b["name"].startswith("BM_ParseMix"))
print(format(int(rate), ","))')
echo "protocol: $rate frames/s (target >= 2,000,000)"
