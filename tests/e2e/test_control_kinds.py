#!/usr/bin/python3
"""`lss-emu ctl kinds` lists every fault kind from the fault-kind table, with
units and ranges, without a daemon; `lss-emu --list-faults` (= `ctl kinds
--markdown`) is the table README.md and docs/control-api.md hold
(scripts/update-readme-table.sh regenerates them)."""
import os
import unittest

from lss_harness import run_cli

TOP = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
KINDS = ["drop_reply", "corrupt_reply", "delay_reply", "truncate_reply", "noise", "silent", "block",
         "external_torque", "heat", "encoder_offset", "duplicate_id"]


class Kinds(unittest.TestCase):
    def test_kinds_lists_every_kind_with_units_and_ranges(self):
        status, out, err = run_cli("ctl", "kinds")
        self.assertEqual(status, 0, err)
        for k in KINDS:
            self.assertIn(k, out)
        for fragment in ["delay_ms 1..60000 ms required", "bytes_per_s 1..baud/10 B/s", "as 0..250 ID",
                         "watts 0..100 W", "servo 0..250 ID"]:
            self.assertIn(fragment, out)

    def test_docs_hold_the_generated_table(self):
        status, out, err = run_cli("--list-faults")
        self.assertEqual(status, 0, err)
        self.assertEqual(run_cli("ctl", "kinds", "--markdown")[1], out)
        for k in KINDS:
            self.assertIn("| `%s` |" % k, out)
        begin, end = "<!-- faults:begin -->\n", "<!-- faults:end -->"
        for doc in ["README.md", os.path.join("docs", "control-api.md")]:
            text = open(os.path.join(TOP, doc)).read()
            self.assertIn(begin, text, doc)
            section = text.split(begin, 1)[1].split(end, 1)[0]
            self.assertEqual(section, out, "%s: fault-kind table is stale: run scripts/update-readme-table.sh" % doc)


if __name__ == "__main__":
    unittest.main()
