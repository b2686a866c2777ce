#!/usr/bin/env python3
"""Tests of bench/soak_report.py on synthetic RSS samples whose figures are known: a flat
program, one growing at a fixed rate, a warm-up left out, the shut-down cut by --end, and a
program with too few samples.

    python3 bench/test_soak_report.py      (a ctest: soak_report_test)
"""

import json
import os
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import soak_report  # noqa: E402

HEADER = "t_s,role,pid,vm_rss_kb,rss_anon_kb,rss_file_kb,vm_size_kb,threads\n"


def rows(role, times, rss):
    """CSV rows of ROLE at TIMES with VmRSS rss(t) and RssAnon rss(t) - 20000."""
    return "".join(f"{t},{role},7,{rss(t)},{rss(t) - 20000},20000,600000,9\n" for t in times)


class SoakReport(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.csv = os.path.join(self.dir.name, "rss.csv")

    def tearDown(self):
        self.dir.cleanup()

    def run_report(self, text, *args):
        with open(self.csv, "w") as f:
            f.write(HEADER + text)
        out = os.path.join(self.dir.name, "report.json")
        p = subprocess.run([sys.executable, os.path.join(HERE, "soak_report.py"), self.csv,
                            "--json", out, *args], capture_output=True, text=True)
        return p, (json.load(open(out)) if os.path.exists(out) else None)

    def test_slopes_warmup_and_end(self):
        times = range(0, 700, 10)
        # Start-up: +5000 kB in the first 100 s, then the leader flat, the follower growing
        # 30 kB/min, the channel flat; at 660 s and after, the shut-down frees 10 MB.
        def leader(t):
            return 40000 + min(t, 100) * 50 - (10000 if t >= 660 else 0)

        def follower(t):
            return 40000 + min(t, 100) * 50 + (t // 2 if t >= 100 else 0)

        text = (rows("leader", times, leader) + rows("follower", times, follower) +
                rows("channel", times, lambda t: 30000))
        p, rep = self.run_report(text, "--warmup", "100", "--end", "650", "--max-slope", "1")
        self.assertEqual(p.returncode, 0, p.stderr)
        lead, foll, chan = (rep["roles"][r] for r in ("leader", "follower", "channel"))
        self.assertEqual(lead["vm_rss_kb"]["first"], 40000)
        self.assertEqual(lead["vm_rss_kb"]["warm"], 45000)
        self.assertEqual(lead["vm_rss_kb"]["last"], 45000)  # the shut-down samples cut
        self.assertEqual(lead["vm_rss_kb"]["min"], 45000)
        self.assertEqual(foll["vm_rss_kb"]["max"], 45000 + 650 // 2)
        self.assertAlmostEqual(lead["vm_rss_kb"]["slope_kb_per_min"], 0.0, places=9)
        self.assertEqual(lead["verdict"], "FLAT")
        self.assertAlmostEqual(foll["vm_rss_kb"]["slope_kb_per_min"], 30.0, places=9)
        self.assertAlmostEqual(foll["rss_anon_kb"]["slope_kb_per_min"], 30.0, places=9)
        self.assertEqual(foll["vm_rss_kb"]["last"], 45000 + 650 // 2)
        self.assertEqual(foll["verdict"], "GROWS")
        self.assertEqual(chan["verdict"], "FLAT")
        self.assertEqual(lead["steady_samples"], len(range(100, 651, 10)))
        self.assertIn("follower", p.stdout)
        self.assertIn("GROWS", p.stdout)

    def test_too_few_samples_fail(self):
        times = range(0, 200, 10)
        text = rows("leader", times, lambda t: 1000) + rows("follower", times, lambda t: 1000)
        text += rows("channel", range(0, 120, 10), lambda t: 1000)  # 2 samples after 100 s
        p, rep = self.run_report(text, "--warmup", "100")
        self.assertEqual(p.returncode, 1)
        self.assertIn("channel", p.stderr)
        self.assertNotIn("channel", rep["roles"])
        self.assertIn("leader", rep["roles"])

    def test_slope_of_a_line(self):
        pts = [(t, 3.0 * t + 7.0) for t in (0.0, 10.0, 25.0, 40.0)]
        self.assertAlmostEqual(soak_report.slope_per_min(pts), 180.0, places=9)
        self.assertIsNone(soak_report.slope_per_min([(5.0, 1.0), (5.0, 2.0)]))


if __name__ == "__main__":
    unittest.main()
