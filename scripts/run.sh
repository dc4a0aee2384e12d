#!/usr/bin/env bash
# Sets up, builds (Release) if needed, and starts the emulator with the embedded
# default bus (six LSS-ST1 servos, IDs 0-5, on /tmp/ttyLSS0). Extra arguments go
# to lss-emu, e.g. scripts/run.sh --servos 1-3 --tcp 127.0.0.1:0
# Without --control (and without --config, whose file says what it wants) it adds
# --control 127.0.0.1:7070, the dashboard's port: when something already listens
# on 7070 it asks for 127.0.0.1:0 instead (the OS picks a free port; READY and
# the `dashboard: http://...` log line say which).
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
"$top/scripts/setup.sh"
# The build's progress (cmake's own lines, one per step) goes to stderr, so stdout stays READY's.
echo "run.sh: building $top/build-release/lss-emu (the first time takes minutes)" >&2
LSS_BUILD_TARGET=lss-emu "$top/scripts/build.sh" "$top/build-release" Release -DLSS_BUILD_BENCH=OFF >&2
control=()
case " $* " in
  *" --control "* | *" --control="* | *" --config "* | *" --config="* | " ctl "* | " replay "* | " sniff "*) ;;
  *)
    if (exec 3<>/dev/tcp/127.0.0.1/7070) 2>/dev/null; then
      echo "run.sh: port 7070 is taken: the control port (dashboard) gets a free one" >&2
      control=(--control 127.0.0.1:0)
    else
      control=(--control 127.0.0.1:7070)
    fi
    ;;
esac
exec "$top/build-release/lss-emu" "${control[@]}" "$@"
