#!/usr/bin/env bash
# Per-tick instruction breakdown of an idle lss-emu (251 servos, MuJoCo) under valgrind's callgrind:
# instrumentation starts after READY and stays on for SECONDS of wall time (the daemon runs far
# behind real time under valgrind; instructions per physics tick do not depend on that). Needs
# valgrind (apt-get install valgrind; not a CI dependency). Prints the table of docs/benchmarks.md.
#   bench/daemon/callgrind.sh [BUILD_DIR] [SECONDS] [SERVOS]     e.g. bench/daemon/callgrind.sh build 30 0-250
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../../build}
secs=${2:-30}
servos=${3:-0-250}
dir=$(mktemp -d /tmp/lss-callgrind.XXXX)
# LSS_CALLGRIND_KEEP=1 keeps the profile and the annotations (the directory is printed).
if [ -n "${LSS_CALLGRIND_KEEP:-}" ]; then echo "callgrind: files in $dir" >&2; else trap 'rm -rf "$dir"' EXIT; fi
valgrind --tool=callgrind --instr-atstart=no --callgrind-out-file="$dir/cg.out" "$build/lss-emu" \
  --servos "$servos" --pty "$dir/tty" --state-dir "$dir/state" --boot-delay 0.3 --log-level warn \
  >"$dir/out" 2>"$dir/err" &
pid=$!
for _ in $(seq 600); do grep -q READY "$dir/out" 2>/dev/null && break; sleep 0.1; done
sleep 2  # past the boot silence
callgrind_control -i on "$pid" >/dev/null
sleep "$secs"
callgrind_control -i off "$pid" >/dev/null
kill -TERM "$pid"
wait "$pid"
callgrind_annotate --inclusive=yes --threshold=100 "$dir/cg.out" >"$dir/incl.txt"
callgrind_annotate --tree=caller --threshold=100 "$dir/cg.out" >"$dir/tree.txt"
exec /usr/bin/python3 "$here/callgrind_table.py" "$dir/incl.txt" "$dir/tree.txt"
