#!/usr/bin/env bash
# Regenerates the README's options table from `lss-emu --list-options` (between
# the options:begin/end markers), its command table from `lss-emu --list-commands`
# (between the commands:begin/end markers) and the fault-kind table of README.md
# and docs/control-api.md from `lss-emu --list-faults` (faults:begin/end).
# tests/e2e checks they agree.
#   scripts/update-readme-table.sh [PATH/TO/lss-emu]
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-$top/build/lss-emu}
table=$(mktemp)
trap 'rm -f "$table"' EXIT
splice() {  # FILE MARKER: replace the text between <!-- MARKER:begin --> and <!-- MARKER:end --> by $table
  /usr/bin/python3 - "$1" "$2" "$table" <<'PY'
import sys
path, marker, table = sys.argv[1], sys.argv[2], open(sys.argv[3]).read()
text = open(path).read()
begin, end = "<!-- %s:begin -->\n" % marker, "<!-- %s:end -->" % marker
head, rest = text.split(begin, 1)
_, tail = rest.split(end, 1)
open(path, "w").write(head + begin + table + end + tail)
PY
}
"$bin" --list-options > "$table"
splice "$top/README.md" options
"$bin" --list-commands > "$table"
splice "$top/README.md" commands
"$bin" --list-faults > "$table"
splice "$top/README.md" faults
splice "$top/docs/control-api.md" faults
