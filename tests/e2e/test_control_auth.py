"""Who may drive the control API (issue 14): with --control-token-file every
request needs `Authorization: Bearer <token>` (401 without it or with a wrong
one); --allow-remote with the control API and no token is refused at start
(exit 2, one line) unless --no-auth is given; the token never reaches the log.
Loopback only: --allow-remote is tested on 127.0.0.1."""

import http.client
import os
import tempfile
import unittest

from lss_harness import Daemon, run_cli

TOKEN = "t0k-e2e-0123456789abcdef"


def get(d, path, token=None):
    host, port = d.ready["control"][len("http://"):].rsplit(":", 1)
    c = http.client.HTTPConnection(host, int(port), timeout=5)
    headers = {"Authorization": "Bearer " + token} if token is not None else {}
    c.request("GET", path, headers=headers)
    r = c.getresponse()
    body = r.read().decode()
    c.close()
    return r.status, body, r.getheader("WWW-Authenticate")


class ControlAuth(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory(prefix="lss-auth-")
        self.token_file = os.path.join(self.dir.name, "token")
        with open(self.token_file, "w") as f:
            f.write(TOKEN + "\n")

    def tearDown(self):
        self.dir.cleanup()

    def test_token_required(self):
        with Daemon("--control", "127.0.0.1:0", "--allow-remote", "--control-token-file", self.token_file,
                    "--timing", "fast", "--physics", "kinematic", boot_delay=0) as d:
            status, body, challenge = get(d, "/v1/servos")
            self.assertEqual(status, 401, body)
            self.assertEqual(challenge, "Bearer")
            self.assertEqual(get(d, "/v1/servos", "wrong-token")[0], 401)
            self.assertEqual(get(d, "/v1/servos", TOKEN[:-1])[0], 401)
            self.assertEqual(get(d, "/v1/servos", TOKEN)[0], 200)
            d.stop()
            self.assertNotIn(TOKEN, d.log())

    def test_ctl_sends_the_token_of_its_token_file(self):
        with Daemon("--control", "127.0.0.1:0", "--control-token-file", self.token_file, "--timing", "fast",
                    "--physics", "kinematic", boot_delay=0) as d:
            def ctl(*args, env=None):
                return run_cli("ctl", "--control", d.ready["control"], *args, env=env)

            rc, _, err = ctl("servos")
            self.assertEqual(rc, 1, err)
            self.assertIn("401", err)
            self.assertIn("--token-file", err)
            rc, out, err = ctl("--token-file", self.token_file, "servos")
            self.assertEqual(rc, 0, err)
            self.assertIn("LSS-", out)
            rc, out, err = ctl("servos", env={"LSS_EMU_CONTROL_TOKEN_FILE": self.token_file})
            self.assertEqual(rc, 0, err)
            wrong = os.path.join(self.dir.name, "wrong")
            with open(wrong, "w") as f:
                f.write("not-the-token\n")
            rc, _, err = ctl("--token-file", wrong, "servos")
            self.assertEqual(rc, 1, err)
            self.assertIn("refused the token", err)
            rc, _, err = ctl("--token-file", os.path.join(self.dir.name, "missing"), "servos")
            self.assertEqual(rc, 2, err)
            self.assertIn("--token-file", err)
            self.assertNotIn(TOKEN, err)

    def test_allow_remote_without_token_is_refused(self):
        status, out, err = run_cli("--pty", "none", "--tcp", "127.0.0.1:0", "--control", "127.0.0.1:0",
                                   "--allow-remote", "--state-dir", self.dir.name)
        self.assertEqual(status, 2, err)
        self.assertEqual(len(err.strip().splitlines()), 1, err)
        self.assertIn("--control-token-file", err)
        self.assertIn("--no-auth", err)

    def test_no_auth_runs_it_open(self):
        with Daemon("--control", "127.0.0.1:0", "--allow-remote", "--no-auth", "--timing", "fast",
                    "--physics", "kinematic", boot_delay=0) as d:
            self.assertEqual(get(d, "/v1/health")[0], 200)

    def test_unreadable_token_file_is_refused(self):
        status, _, err = run_cli("--pty", "none", "--tcp", "127.0.0.1:0", "--control", "127.0.0.1:0",
                                 "--control-token-file", os.path.join(self.dir.name, "missing"),
                                 "--state-dir", self.dir.name)
        self.assertEqual(status, 2, err)
        self.assertIn("missing", err)


if __name__ == "__main__":
    unittest.main()
