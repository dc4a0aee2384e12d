"""Clients come and go: pty clients close and reopen at will (the link stays,
the daemon never sees EIO); two TCP clients both see every reply, and so does
the pty; a TCP client that stops reading is dropped without stalling the pty."""

import os
import socket
import time
import unittest

from lss_harness import Daemon, query, read_reply, wait_answering


class Clients(unittest.TestCase):
    def test_pty_reconnects(self):
        with Daemon() as d:
            link = os.readlink(d.pty_path)
            for i in range(6):
                with d.open_pty() as p:
                    if i == 0:
                        wait_answering(p, 2)
                    self.assertEqual(query(p, "#2QID"), "*2QID2", "attempt %d" % i)
                self.assertEqual(os.readlink(d.pty_path), link)
            self.assertTrue(d.alive())
            self.assertIn("client closed", d.log())

    def test_two_tcp_clients_and_pty_see_replies(self):
        with Daemon() as d:
            a, b = d.connect_tcp(), d.connect_tcp()
            with d.open_pty() as p:
                wait_answering(a, 3)
                time.sleep(0.05)
                for s in (b,):  # drain what b saw of the wait
                    s.settimeout(0.05)
                    try:
                        while s.recv(4096):
                            pass
                    except socket.timeout:
                        pass
                p.reset_input_buffer()
                self.assertEqual(query(a, "#3QID"), "*3QID3")
                self.assertEqual(read_reply(b, 0.5), b"*3QID3\r")
                self.assertEqual(read_reply(p, 0.5), b"*3QID3\r")
                b.sendall(b"#4QID\r")
                self.assertEqual(read_reply(a, 0.5), b"*4QID4\r")
                self.assertEqual(read_reply(b, 0.5), b"*4QID4\r")
            a.close()
            b.close()

    def test_slow_tcp_client_does_not_stall_the_pty(self):
        with Daemon("--timing", "fast") as d, d.open_pty(timeout=1.0) as p:
            slow = d.connect_tcp(rcvbuf=4096)  # connects, never reads
            wait_answering(p, 0)
            p.reset_input_buffer()
            batch = b"#0QID\r" * 500
            reply = b"*0QID0\r"
            t0 = time.monotonic()
            worst = 0.0
            for _ in range(120):
                tb = time.monotonic()
                p.write(batch)
                got = p.read(len(reply) * 500)
                worst = max(worst, time.monotonic() - tb)
                self.assertEqual(got, reply * 500)
                if "disconnecting" in d.log():
                    break
            self.assertIn("disconnecting", d.log(), "slow client never dropped")
            self.assertLess(worst, 1.0, "the pty stalled behind the slow client")
            # The pty keeps answering at once.
            self.assertEqual(query(p, "#0QID"), "*0QID0")
            slow.settimeout(2.0)
            try:
                while slow.recv(65536):
                    pass
            except (ConnectionResetError, socket.timeout):
                pass
            slow.close()
            self.assertTrue(d.alive())
            self.assertLess(time.monotonic() - t0, 30)


if __name__ == "__main__":
    unittest.main()
