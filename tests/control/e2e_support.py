"""Support for the control API's end-to-end tests (tests/e2e/test_control_*.py,
tests/e2e/test_faults_*.py): start a real lss-emu with a pty and a control port,
talk LSS through the pty with pyserial and the API over HTTP with urllib.

The daemon binary: $LSS_EMU, else <repo>/build/lss-emu (lss_harness.binary).
"""
import json
import os
import sys
import time
import urllib.error
import urllib.request

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "e2e"))
from lss_harness import Daemon as Process, binary  # noqa: E402,F401  (binary is re-exported)


class Daemon:
    """One lss-emu process (tests/e2e/lss_harness.py starts and stops it) with a
    pty and a control port on 127.0.0.1:0, and the pty already open."""

    def __init__(self, servos="1-3", boot_delay=0.3, extra=(), physics=None):
        args = ["--control", "127.0.0.1:0", "--servos", servos, "--log-level", "info"]
        if physics:
            args += ["--physics", physics]
        args += list(extra)
        self.process = Process(*args, boot_delay=boot_delay, tcp=False, ready_timeout=20.0).start()
        self.ready = self.process.ready
        self.url = self.ready["control"]
        self.port = self.process.open_pty(timeout=0)
        # Servos listen after the boot delay.
        time.sleep(boot_delay + 0.2)

    def stderr(self):
        return self.process.log()

    def close(self):
        if self.port is not None:
            self.port.close()
            self.port = None
        self.process.__exit__(None, None, None)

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
