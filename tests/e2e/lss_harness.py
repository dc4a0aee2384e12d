"""THE harness of the end-to-end tests (tests/e2e/test_*.py): starts lss-emu
($LSS_EMU, else build/lss-emu) on an ephemeral pty path, a temporary state
directory and TCP port 0, reads its READY line, and stops it with SIGTERM.
Tests talk to it with pyserial exactly as host software would; ControlDaemon
adds the control API (HTTP with urllib) for the control and fault tests. Run
with /usr/bin/python3 (Debian's python3-serial); CTest puts this folder on
PYTHONPATH."""

import json
import os
import select
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import urllib.error
import urllib.request

import serial

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_BINARY = os.path.join(HERE, "..", "..", "build", "lss-emu")


def binary():
    """Path of the lss-emu executable under test (LSS_EMU overrides)."""
    return os.environ.get("LSS_EMU", DEFAULT_BINARY)


class StartFailed(Exception):
    pass


class Daemon:
    """One lss-emu process. Use as a context manager; stop() returns the exit status."""

    def __init__(self, *args, boot_delay=0.3, tcp=True, pty=True, pty_path=None, state_dir=None, workdir=None,
                 ready_timeout=10.0):
        self.workdir = workdir or tempfile.mkdtemp(prefix="lss-e2e-")
        self.own_workdir = workdir is None
        self.pty_path = (pty_path or os.path.join(self.workdir, "ttyLSS0")) if pty else None
        self.state_dir = state_dir or os.path.join(self.workdir, "state")
        self.stderr_path = os.path.join(self.workdir, "stderr.log")
        cmd = [binary(), "--state-dir", self.state_dir]
        if pty:
            cmd += ["--pty", self.pty_path]
        else:
            cmd += ["--pty", "none"]
        if tcp:
            cmd += ["--tcp", "127.0.0.1:0"]
        if boot_delay is not None:
            cmd += ["--boot-delay", str(boot_delay)]
        cmd += list(args)
        self.cmd = cmd
        self.ready_timeout = ready_timeout
        self.proc = None
        self.ready = None
        self.ready_at = None
        self.exec_at = None
        self.returncode = None

    def start(self):
        self._stderr = open(self.stderr_path, "wb")
        self.exec_at = time.monotonic()
        self.proc = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=self._stderr)
        line = b""
        deadline = time.monotonic() + self.ready_timeout
        while not line.endswith(b"\n"):
            left = deadline - time.monotonic()
            if left <= 0:
                self.kill()
                raise StartFailed("no READY line within %.1f s; stderr:\n%s" % (self.ready_timeout, self.log()))
            r, _, _ = select.select([self.proc.stdout], [], [], left)
            if r:
                b = os.read(self.proc.stdout.fileno(), 1)
                if not b:
                    self.proc.wait()
                    raise StartFailed("exited with %s before READY; stderr:\n%s" % (self.proc.returncode, self.log()))
                line += b
        self.ready_at = time.monotonic()
        text = line.decode()
        if not text.startswith("READY "):
            self.kill()
            raise StartFailed("first stdout line is not READY: %r" % text)
        self.ready_line = text.rstrip("\n")
        self.ready = json.loads(text[len("READY "):])
        return self

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        if self.proc and self.proc.poll() is None:
            self.stop()
        if self.own_workdir:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def log(self):
        try:
            with open(self.stderr_path, "rb") as f:
                return f.read().decode(errors="replace")
        except OSError:
            return ""

    def tcp_address(self):
        host, port = self.ready["tcp"].rsplit(":", 1)
        return host, int(port)

    def connect_tcp(self, timeout=2.0, rcvbuf=None):
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        if rcvbuf:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, rcvbuf)
        s.settimeout(timeout)
        s.connect(self.tcp_address())
        s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        return s

    def open_pty(self, baud=115200, timeout=0.2):
        return serial.Serial(self.pty_path, baud, timeout=timeout)

    def alive(self):
        return self.proc.poll() is None

    def stop(self, sig=signal.SIGTERM, timeout=10.0):
        self.proc.send_signal(sig)
        try:
            self.returncode = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.kill()
            raise AssertionError("lss-emu did not exit within %.0f s of signal %d" % (timeout, sig))
        self._stderr.close()
        self.proc.stdout.close()
        return self.returncode

    def kill(self):
        if self.proc and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        if self.proc:
            self.proc.stdout.close()


def read_reply(port, timeout=0.2):
    """One reply frame (up to and including b'\\r') from a pyserial port or socket; b'' on timeout."""
    deadline = time.monotonic() + timeout
    out = b""
    while not out.endswith(b"\r"):
        left = deadline - time.monotonic()
        if left <= 0:
            return out
        if isinstance(port, socket.socket):
            port.settimeout(left)
            try:
                b = port.recv(1)
            except socket.timeout:
                return out
            if not b:
                return out
        else:
            port.timeout = left
            b = port.read(1)
            if not b:
                return out
        out += b
    return out


def query(port, text, timeout=0.2):
    """Sends one command line (\\r added) and returns the reply text without '\\r', or None."""
    data = text.encode() + b"\r"
    if isinstance(port, socket.socket):
        port.sendall(data)
    else:
        port.write(data)
    r = read_reply(port, timeout)
    if not r.endswith(b"\r"):
        return None
    return r[:-1].decode()


def wait_answering(port, servo_id=0, timeout=5.0):
    """Queries until the servo answers (boot silence over); returns the seconds waited.
    The answer to an earlier probe can come late on a loaded machine: what else
    arrives within 0.1 s after the first answer is read and dropped, so the
    caller's next query reads its own reply."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if query(port, "#%dQID" % servo_id, timeout=0.1) is not None:
            waited = time.monotonic() - t0
            while read_reply(port, 0.1):
                pass
            return waited
    raise AssertionError("servo %d never answered within %.1f s" % (servo_id, timeout))


def room_config(directory, ambient_dc):
    """Writes a config file setting the room's temperature (tenths of °C) into `directory` and
    returns its path: with `--config PATH` the servos start at that ambient, not 25 °C."""
    path = os.path.join(directory, "room.toml")
    with open(path, "w") as f:
        f.write("ambient_dc = %d\n" % ambient_dc)
    return path


def run_cli(*args, timeout=10.0, env=None):
    """Runs lss-emu to completion (option errors, --help, ctl) with `env` added to the
    environment; returns (status, stdout, stderr)."""
    p = subprocess.run([binary()] + list(args), stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=timeout,
                       env=dict(os.environ, **(env or {})))
    return p.returncode, p.stdout.decode(errors="replace"), p.stderr.decode(errors="replace")


class ControlDaemon(Daemon):
    """A Daemon started at once with a pty and a control port on 127.0.0.1:0,
    the pty already open (self.port) and the servos past their boot delay; the
    control and fault tests drive it over HTTP and the pty. close() stops it."""

    def __init__(self, servos="1-3", boot_delay=0.3, extra=(), physics=None):
        args = ["--control", "127.0.0.1:0", "--servos", servos, "--log-level", "info"]
        if physics:
            args += ["--physics", physics]
        args += list(extra)
        super().__init__(*args, boot_delay=boot_delay, tcp=False, ready_timeout=20.0)
        self.start()
        self.url = self.ready["control"]
        self.port = self.open_pty(timeout=0)
        # Servos listen after the boot delay, counted on the daemon's clock: wait until the API says
        # none is booting any more (a loaded machine may finish the boot later than a fixed sleep).
        time.sleep(boot_delay)
        try:
            wait_until(lambda: all(s["power_state"] != "booting" for s in self.get("/v1/servos?brief=1")[1]),
                       boot_delay + 10.0, interval_s=0.02, what="every servo past its boot")
        except BaseException:
            self.close()
            raise

    def stderr(self):
        return self.log()

    def close(self):
        if self.port is not None:
            self.port.close()
            self.port = None
        self.__exit__(None, None, None)

    # ---- HTTP -------------------------------------------------------------
    def http(self, method, path, body=None, raw=None):
        """Returns (status, parsed JSON body)."""
        data = raw if raw is not None else (json.dumps(body).encode() if body is not None else None)
        req = urllib.request.Request(self.url + path, data=data, method=method)
        if data is not None:
            req.add_header("Content-Type", "application/json")
        try:
            with urllib.request.urlopen(req, timeout=10) as resp:
                return resp.status, json.loads(resp.read() or b"null")
        except urllib.error.HTTPError as e:
            return e.code, json.loads(e.read() or b"null")

    def get(self, path):
        return self.http("GET", path)

    def add_fault(self, **body):
        status, j = self.http("POST", "/v1/faults", body)
        if status != 201:
            raise AssertionError("POST /v1/faults %r -> %d %r" % (body, status, j))
        return j["id"]

    def remove_fault(self, fid):
        status, j = self.http("DELETE", "/v1/faults/" + fid)
        if status != 200:
            raise AssertionError("DELETE /v1/faults/%s -> %d %r" % (fid, status, j))

    def servo(self, sid):
        status, j = self.get("/v1/servos/%d" % sid)
        if status != 200:
            raise AssertionError("GET /v1/servos/%d -> %d %r" % (sid, status, j))
        return j

    # ---- LSS over the pty ---------------------------------------------------
    def drain(self, quiet_s=0.05):
        """Discards whatever arrives until the line has been quiet for quiet_s."""
        end = time.monotonic() + quiet_s
        while time.monotonic() < end:
            if self.port.in_waiting:
                self.port.read(self.port.in_waiting)
                end = time.monotonic() + quiet_s
            time.sleep(0.005)

    def send(self, text):
        self.port.write(text.encode())
        self.port.flush()

    def read_for(self, seconds):
        """Everything received during `seconds`."""
        out = b""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            n = self.port.in_waiting
            if n:
                out += self.port.read(n)
            else:
                time.sleep(0.002)
        return out

    def query(self, text, timeout_s=0.5):
        """Sends a query; returns (reply bytes up to and including \\r, or what came
        before the timeout, seconds from the write to the \\r or None)."""
        self.drain(0.02)
        t0 = time.monotonic()
        self.send(text)
        out = b""
        while time.monotonic() - t0 < timeout_s:
            n = self.port.in_waiting
            if n:
                out += self.port.read(n)
                if b"\r" in out:
                    return out, time.monotonic() - t0
            else:
                time.sleep(0.001)
        return out, None

    def value(self, sid, cmd, timeout_s=0.5):
        """The integer a query answers (`#<sid><cmd>` → `*<sid><CMD><n>`), or None."""
        reply, _ = self.query("#%d%s\r" % (sid, cmd), timeout_s)
        prefix = ("*%d%s" % (sid, cmd.upper().rstrip("0123456789"))).encode()
        if not reply.endswith(b"\r") or not reply.startswith(prefix):
            return None
        try:
            return int(reply[len(prefix):-1])
        except ValueError:
            return None


def wait_until(predicate, timeout_s, interval_s=0.05, what="condition"):
    """Polls predicate() until it returns a truthy value; returns it or raises."""
    end = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < end:
        last = predicate()
        if last:
            return last
        time.sleep(interval_s)
    raise AssertionError("%s not reached within %.1f s (last: %r)" % (what, timeout_s, last))
