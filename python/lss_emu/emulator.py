"""Emulator: one lss-emu daemon as a context manager. It starts the daemon on a
fresh temporary pty path, a temporary state directory and ephemeral TCP and
control ports, waits for its READY line, and on exit stops it with SIGTERM and
checks that it exited 0, keeping its log (stderr) when anything failed."""

import json
import os
import re
import shutil
import signal
import subprocess
import tempfile
import threading
import time

from .binary import find_binary
from .control import ControlClient

LOOPBACK_ANY_PORT = "127.0.0.1:0"


class EmulatorError(Exception):
    """lss-emu could not be started or did not stop cleanly; the message holds its own error line."""


class StartError(EmulatorError):
    """The daemon exited (or never said READY) at start."""


class UnknownOption(StartError, TypeError):
    """A keyword that is not an option of lss-emu."""


def option_args(options):
    """Keyword options as command-line arguments: boot_delay=0.3 -> --boot-delay 0.3,
    True -> a bare flag, False/None -> left out, a list -> comma-separated."""
    args = []
    for key, value in options.items():
        flag = "--" + key.replace("_", "-")
        if value is None or value is False:
            continue
        if value is True:
            args.append(flag)
        elif isinstance(value, (list, tuple)):
            args += [flag, ",".join(str(v) for v in value)]
        else:
            args += [flag, str(value)]
    return args


def daemon_error_line(log_text):
    """The daemon's own error message (from its last "lss-emu: ... error:" on), else its last lines."""
    at = max(log_text.rfind("lss-emu: error:"), log_text.rfind("lss-emu: internal error:"))
    if at >= 0:
        return log_text[at:].strip()
    lines = log_text.strip().splitlines()
    return "\n".join(lines[-10:]) if lines else "(no output on stderr)"


def _endpoint(value, what):
    if value is True:
        return LOOPBACK_ANY_PORT
    if value is False or value is None:
        return None
    if isinstance(value, str):
        return value
    raise TypeError("%s: expected True, False or 'HOST:PORT', got %r" % (what, value))


class Emulator(ControlClient):
    """One lss-emu daemon.

    ``Emulator(servos="1-3", model="LSS-HS1", timing="fast", boot_delay=0.3, ...)``: every
    keyword is an lss-emu option (``boot_delay`` is ``--boot-delay``; see ``lss-emu --help``;
    ``servos`` left out: the daemon's 0-5, or the ``config`` file's), plus these, which the
    package manages:

    - ``pty``: the pty path (default: a fresh temporary one; False: none),
    - ``tcp``, ``control``, ``rfc2217``: True (default for tcp and control) listens on
      127.0.0.1 port 0, a "HOST:PORT" string there, False not at all,
    - ``state_dir``: EEPROM directory (default: a fresh temporary one),
    - ``extra_args``: more command-line arguments, as they are,
    - ``binary``: the executable (default: $LSS_EMU, PATH, the repository's build dirs),
    - ``workdir``: where the pty link, state and log go (default: a temporary directory,
      removed after a clean stop and after a failed start, whose error carries the log;
      kept after a failure once started, or always with ``keep_workdir=True``),
    - ``ready_timeout``: seconds to wait for READY.

    Once started (``with Emulator(...) as emu:``) it is a ControlClient of its control API
    (``emu.servos()``, ``emu.add_fault("drop_reply", servo=1)``, ...) and has ``.pty``,
    ``.tcp_url`` (``socket://...``), ``.control_url``, ``.rfc2217_url`` and ``.ready``.
    """

    def __init__(self, servos=None, *, pty=True, tcp=True, control=True, rfc2217=False, state_dir=None,
                 extra_args=(), binary=None, workdir=None, ready_timeout=20.0, env=None, keep_workdir=False,
                 **options):
        super().__init__()
        self.options = dict(options) if servos is None else dict(servos=servos, **options)
        self._pty_arg = pty
        self._tcp = _endpoint(tcp, "tcp")
        self._control = _endpoint(control, "control")
        self._rfc2217 = _endpoint(rfc2217, "rfc2217")
        self._state_dir = state_dir
        self.extra_args = list(extra_args)
        self.binary = binary
        self.workdir = workdir
        self._own_workdir = workdir is None and not keep_workdir
        self.ready_timeout = ready_timeout
        self.env = env
        self.proc = None
        self.ready = None
        self.returncode = None
        self.log_path = None
        self.pty = self.tcp_url = self.control_url = self.rfc2217_url = None
        self._port = None
        self._failed = False

    # ---- life cycle --------------------------------------------------------
    def command(self):
        """The command line start() runs (the binary is looked up here)."""
        args = [self.binary or find_binary()]
        if self._pty_arg is True:
            args += ["--pty", os.path.join(self.workdir, "ttyLSS")]
        elif self._pty_arg:
            args += ["--pty", str(self._pty_arg)]
        else:
            args += ["--pty", "none"]
        args += ["--state-dir", self._state_dir or os.path.join(self.workdir, "state")]
        for flag, value in (("--tcp", self._tcp), ("--control", self._control), ("--rfc2217", self._rfc2217)):
            if value:
                args += [flag, value]
        return args + option_args(self.options) + self.extra_args

    def start(self):
        """Starts the daemon and waits for READY; raises StartError (or UnknownOption) with its error line."""
        if self.proc is not None:
            raise EmulatorError("already started")
        if self.workdir is None:
            self.workdir = tempfile.mkdtemp(prefix="lss-emu-")
        os.makedirs(self.workdir, exist_ok=True)
        try:
            cmd = self.command()
        except Exception:
            self._cleanup()
            raise
        self.log_path = os.path.join(self.workdir, "lss-emu.log")
        env = dict(os.environ, **(self.env or {}))
        with open(self.log_path, "wb") as log:
            self.proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=log, env=env)
        line = self._read_ready_line()
        if line is None or not line.startswith("READY "):
            self._start_failed(cmd, line)
        self.ready = json.loads(line[len("READY "):])
        self.pty = self.ready.get("pty")
        self.tcp_url = "socket://" + self.ready["tcp"] if "tcp" in self.ready else None
        self.control_url = self.url = self.ready.get("control")
        token_file = self.options.get("control_token_file")
        if token_file:  # the daemon checked it; its client sends it (the daemon strips the same way)
            with open(token_file) as f:
                self.token = f.read().rstrip(" \t\r\n")
        self.rfc2217_url = self.ready.get("rfc2217")
        return self

    def _read_ready_line(self):
        got = {}

        def reader():
            first = self.proc.stdout.readline()
            got["line"] = first.decode(errors="replace").rstrip("\n") if first else None
            done.set()
            for _ in self.proc.stdout:  # keep the pipe drained; the daemon prints nothing else
                pass

        done = threading.Event()
        threading.Thread(target=reader, daemon=True, name="lss-emu-stdout").start()
        if not done.wait(self.ready_timeout):
            return None
        return got["line"]

    def _start_failed(self, cmd, line):
        try:
            status = self.proc.wait(0.5 if line is None else 5.0)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.returncode = self.proc.wait()
            status = None
        else:
            self.returncode = status  # stop() has nothing left to do
        log = self.log()
        self._cleanup()  # an own workdir goes: the error below carries what the log said
        kept = "log kept at %s" % self.log_path if os.path.exists(self.log_path) else "its workdir removed; the log's end below"
        if status is None:
            raise StartError("lss-emu said no READY within %.0f s (%s):\n%s"
                             % (self.ready_timeout, kept, daemon_error_line(log)))
        unknown = self._unknown_keywords(cmd[0])
        message = daemon_error_line(log)
        if unknown:
            raise UnknownOption("Emulator() got unknown keyword argument%s %s (lss-emu has no option %s): %s"
                                % ("s" if len(unknown) > 1 else "", ", ".join(repr(k) for k in unknown),
                                   ", ".join("--" + k.replace("_", "-") for k in unknown), message))
        raise StartError("lss-emu exited with status %s at start%s: %s"
                         % (status, " (log kept at %s)" % self.log_path if os.path.exists(self.log_path) else "",
                            message))

    def _unknown_keywords(self, binary):
        try:
            text = subprocess.run([binary, "--help"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                  timeout=10).stdout.decode(errors="replace")
        except (OSError, subprocess.SubprocessError):
            return []
        known = set(re.findall(r"--([a-z0-9][a-z0-9-]*)", text))
        return [k for k in self.options if k.replace("_", "-") not in known]

    def stop(self, timeout=10.0):
        """SIGTERM, then waits; returns the exit status and raises EmulatorError (with the
        daemon's log) unless it is 0. The workdir is removed after a clean stop."""
        if self.proc is None or self.returncode is not None:
            return self.returncode
        self.close_port()
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
        try:
            self.returncode = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.returncode = self.proc.wait()
            self._failed = True
            raise EmulatorError("lss-emu did not exit within %.0f s of SIGTERM (killed; log kept at %s):\n%s"
                                % (timeout, self.log_path, self.log_tail()))
        if self.returncode != 0:
            self._failed = True
            raise EmulatorError("lss-emu exited with status %s (log kept at %s):\n%s"
                                % (self.returncode, self.log_path, self.log_tail()))
        self._cleanup()
        return self.returncode

    def mark_failed(self):
        """Keeps the workdir (log, state) after stop, as after a failure."""
        self._failed = True

    def _cleanup(self):
        if self.proc is not None and self.proc.stdout is not None:
            self.proc.stdout.close()
        if self._own_workdir and not self._failed and self.workdir:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def __enter__(self):
        return self.start()

    def __exit__(self, exc_type, exc, tb):
        if exc is not None:
            self._failed = True
        try:
            self.stop()
        except EmulatorError as e:
            if exc is None:
                raise
            exc.add_note(str(e))
            return False
        if exc is not None:
            exc.add_note("lss-emu log kept at %s; its last lines:\n%s" % (self.log_path, self.log_tail(20)))
        return False

    # ---- its log -----------------------------------------------------------
    def log(self):
        """Everything the daemon wrote on stderr so far."""
        try:
            with open(self.log_path, "rb") as f:
                return f.read().decode(errors="replace")
        except (OSError, TypeError):
            return ""

    def log_tail(self, lines=40):
        return "\n".join(self.log().splitlines()[-lines:])

    # ---- talking LSS over the pty ------------------------------------------
    def serial(self, baud=None, timeout=0.2):
        """A new pyserial port on the pty, at `baud` (default: the bus baud)."""
        import serial  # pyserial; imported here so the control client works without it

        if not self.pty:
            raise EmulatorError("this emulator has no pty (pty=False)")
        return serial.Serial(self.pty, baud or self._bus_baud(), timeout=timeout)

    def _bus_baud(self):
        if "baud" in self.options and self.options["baud"]:
            return int(self.options["baud"])
        return self.bus()["baud"] if self.url else 115200

    def send(self, text):
        """Writes a command line to the pty (a '\\r' is added when it has no line end)."""
        if self._port is None:
            self._port = self.serial()
        data = text.encode() if isinstance(text, str) else bytes(text)
        if not data.endswith((b"\r", b"\n")):
            data += b"\r"
        self._port.write(data)

    def query(self, text, timeout=0.2):
        """Sends a query on the pty and returns the reply without its '\\r' (``"*5QD900"``),
        or None when none came within `timeout` seconds. Stale input is discarded first."""
        if self._port is None:
            self._port = self.serial()
        self._port.reset_input_buffer()
        self.send(text)
        self._port.timeout = timeout
        reply = self._port.read_until(b"\r")
        return reply[:-1].decode(errors="replace") if reply.endswith(b"\r") else None

    def close_port(self):
        if self._port is not None:
            self._port.close()
            self._port = None

    def wait_answering(self, servo_id, timeout=10.0):
        """Queries `#<id>QID` until the servo answers (its boot silence over)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.query("#%dQID" % servo_id, timeout=0.05) is not None:
                return
        raise TimeoutError("servo %d did not answer within %.1f s" % (servo_id, timeout))
