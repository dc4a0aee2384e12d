"""A client of lss-emu's HTTP/JSON control API (docs/control-api.md), standard
library only. Every endpoint is one method; an error answer raises ControlError
with the API's own message."""

import json
import time
import urllib.error
import urllib.parse
import urllib.request


class ControlError(Exception):
    """The control API refused a request (status 4xx/5xx); `status` and `error` hold its answer."""

    def __init__(self, method, path, status, error):
        super().__init__("%s %s -> %d: %s" % (method, path, status, error))
        self.status = status
        self.error = error


class Fault(dict):
    """A fault the API added (its JSON object); `.id` names it, `.remove()` removes it."""

    def __init__(self, client, body):
        super().__init__(body)
        self._client = client

    @property
    def id(self):
        return self["id"]

    def remove(self):
        """DELETE /v1/faults/{id}: normal behaviour comes back at once."""
        return self._client.remove_fault(self.id)


class ControlClient:
    """The control API at `url` (``http://127.0.0.1:PORT``); `bus` picks one bus of a
    daemon with several (the plain paths act on the first); `token` is the daemon's
    ``--control-token-file`` token, sent as ``Authorization: Bearer ...``."""

    def __init__(self, url=None, bus=None, timeout=10.0, token=None):
        self.url = url
        self.bus_name = bus
        self.timeout = timeout
        self.token = token

    # ---- the endpoints -----------------------------------------------------
    def health(self):
        """GET /v1/health: status, version, buses, virtual time."""
        return self.request("GET", "/v1/health", scoped=False)

    def servos(self):
        """GET /v1/servos: every servo, in slot order."""
        return self.request("GET", "/v1/servos")

    def servo(self, servo_id):
        """GET /v1/servos/{id}: one servo (by the ID it answers to now)."""
        return self.request("GET", "/v1/servos/%d" % servo_id)

    def power(self, servo_id, action):
        """POST /v1/servos/{id}/power with action "off", "on" or "cycle"; the servo after it."""
        return self.request("POST", "/v1/servos/%d/power" % servo_id, {"action": action})

    def mode(self, servo_id, mode):
        """POST /v1/servos/{id}/mode: "serial", "rc_position" or "rc_wheel" (the button menu)."""
        return self.request("POST", "/v1/servos/%d/mode" % servo_id, {"mode": mode})

    def environment(self, supply_mv=None, ambient_dc=None):
        """GET /v1/environment, or PUT it when a field is given; the environment after it."""
        body = {k: v for k, v in (("supply_mv", supply_mv), ("ambient_dc", ambient_dc)) if v is not None}
        return self.request("PUT", "/v1/environment", body) if body else self.request("GET", "/v1/environment")

    def add_fault(self, kind, servo=None, **params):
        """POST /v1/faults: `kind`, `servo` (None: the whole bus) and the kind's parameters
        (probability, duration_ms, delay_ms, watts, ...). Returns a Fault handle."""
        body = {"kind": kind}
        if servo is not None:
            body["servo"] = servo
        body.update(params)
        return Fault(self, self.request("POST", "/v1/faults", body))

    def faults(self):
        """GET /v1/faults: the active faults, oldest first."""
        return [Fault(self, f) for f in self.request("GET", "/v1/faults")]

    def fault(self, fid):
        """GET /v1/faults/{fid}."""
        return Fault(self, self.request("GET", "/v1/faults/" + urllib.parse.quote(fid)))

    def remove_fault(self, fid):
        """DELETE /v1/faults/{fid}."""
        return self.request("DELETE", "/v1/faults/" + urllib.parse.quote(fid))

    def clear_faults(self):
        """DELETE /v1/faults: removes every fault; returns how many."""
        return self.request("DELETE", "/v1/faults")["removed"]

    def bus(self):
        """GET /v1/bus (or /v1/buses/{name}): baud, wire counters, environment, real-time figures."""
        if self.bus_name is not None:
            return self.request("GET", "/v1/buses/" + urllib.parse.quote(self.bus_name), scoped=False)
        return self.request("GET", "/v1/bus")

    def buses(self):
        """GET /v1/buses: every bus."""
        return self.request("GET", "/v1/buses", scoped=False)

    def on_bus(self, name):
        """A client of the same daemon acting on the bus `name`."""
        return ControlClient(self.url, name, self.timeout, self.token)

    # ---- helpers -----------------------------------------------------------
    def wait_status(self, servo_id, status, timeout=10.0, interval=0.05):
        """Polls GET /v1/servos/{id} until its `status` (as Q) is `status`; returns the servo.
        Raises TimeoutError naming the last status seen."""
        deadline = time.monotonic() + timeout
        while True:
            s = self.servo(servo_id)
            if s["status"] == status:
                return s
            if time.monotonic() >= deadline:
                raise TimeoutError("servo %d: status %s after %.1f s, waited for %s (safe_mode_reason %s)"
                                   % (servo_id, s["status"], timeout, status, s.get("safe_mode_reason")))
            time.sleep(interval)

    def wait_booted(self, timeout=10.0, interval=0.02):
        """Waits until no powered servo is in its boot silence; returns the servos."""
        deadline = time.monotonic() + timeout
        while True:
            servos = self.servos()
            booting = [s["id"] for s in servos if s["power_state"] == "booting"]
            if not booting:
                return servos
            if time.monotonic() >= deadline:
                raise TimeoutError("servos %s still booting after %.1f s" % (booting, timeout))
            time.sleep(interval)

    def request(self, method, path, body=None, scoped=True):
        """One request; `path` starts with /v1/ and is put under /v1/buses/{name} when a bus is picked.
        Returns the parsed JSON answer; raises ControlError on an error status."""
        if self.url is None:
            raise ControlError(method, path, 0, "no control URL (the emulator is not running)")
        if scoped and self.bus_name is not None:
            path = "/v1/buses/" + urllib.parse.quote(self.bus_name) + path[len("/v1"):]
        data = json.dumps(body).encode() if body is not None else None
        req = urllib.request.Request(self.url + path, data=data, method=method)
        if data is not None:
            req.add_header("Content-Type", "application/json")
        if self.token:
            req.add_header("Authorization", "Bearer " + self.token)
        try:
            with urllib.request.urlopen(req, timeout=self.timeout) as r:
                return json.loads(r.read() or b"null")
        except urllib.error.HTTPError as e:
            text = e.read().decode(errors="replace")
            try:
                error = json.loads(text)["error"]
            except (ValueError, KeyError, TypeError):
                error = text or e.reason
            raise ControlError(method, path, e.code, error) from None
