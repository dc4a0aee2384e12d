#!/usr/bin/env bash
# Regenerates the README's command table from `lss-emu --list-commands`
# (between the commands:begin/end markers). tests/e2e checks they agree.
#   scripts/update-readme-table.sh [PATH/TO/lss-emu]
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-$top/build/lss-emu}
table=$(mktemp)
trap 'rm -f "$table"' EXIT
"$bin" --list-commands > "$table"
/usr/bin/python3 - "$top/README.md" "$table" <<'PY'
import sys
readme, table = sys.argv[1], open(sys.argv[2]).read()
text = open(readme).read()
begin, end = "<!-- commands:begin -->\n", "<!-- commands:end -->"
head, rest = text.split(begin, 1)
_, tail = rest.split(end, 1)
open(readme, "w").write(head + begin + table + end + tail)
PY
