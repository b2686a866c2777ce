#!/usr/bin/env python3
"""ctest compose_results: scripts/compose_results.py, what scripts/compose-demo judges a run
by, on JSON files written here (the shapes teleop merge, teleop sim and the programs write)."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts",
                      "compose_results.py")


def run(*args):
    p = subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


def summary(track, delayed):
    return {"controllers": {"afpd_d": {"rms_tracking_error": track,
                                       "rms_delayed_tracking_error": delayed}}}


def role(name, sched=True, locked=False):
    return {"role": name, "pair": 0,
            "period_jitter_us": {"p50": 40.0, "p99": 300.0, "p999": 900.0, "max": 2000.0},
            "measured_delay_s": {"one_way": {"p50": 0.0001, "p99": 0.0003}},
            "forward": {"release_error_us": {"p99": 150.0}},
            "backward": {"release_error_us": {"p99": 160.0}},
            "realtime": {"requested_priority": 80, "sched_fifo": sched,
                         "sched_fifo_error": None if sched else "sched_setscheduler: Operation not permitted",
                         "memory_locked": locked,
                         "memory_lock_error": None if locked else "mlockall: Cannot allocate memory",
                         "memlock_limit_bytes": 8388608, "receive_threads_promoted": 2}}


class ComposeResults(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.d = self.dir.name

    def tearDown(self):
        self.dir.cleanup()

    def write(self, name, obj):
        path = os.path.join(self.d, name)
        with open(path, "w") as f:
            json.dump(obj, f)
        return path

    def test_compare_within_and_outside_the_tolerance(self):
        sim = self.write("sim.json", summary(0.2, 0.1))
        near = self.write("near.json", summary(0.205, 0.098))   # +2.5 %, -2 %
        far = self.write("far.json", summary(0.21, 0.1))         # +5 %
        code, out = run("compare", near, sim, "0.03")
        self.assertEqual(code, 0, out)
        self.assertEqual(out.count("ok  "), 2, out)
        code, out = run("compare", far, sim, "0.03")
        self.assertEqual(code, 1, out)
        self.assertIn("FAIL  afpd_d rms_tracking_error", out)
        self.assertIn("+5.00 %", out)

    def test_compare_fails_on_a_missing_metric_or_controller(self):
        sim = self.write("sim.json", summary(0.2, 0.1))
        null = self.write("null.json", summary(None, 0.1))  # a run that ended before t_settle
        self.assertEqual(run("compare", null, sim, "0.03")[0], 1)
        other = self.write("other.json", {"controllers": {"pd_d": {}}})
        self.assertEqual(run("compare", other, sim, "0.03")[0], 1)

    def test_bad_input_is_exit_2(self):
        sim = self.write("sim.json", summary(0.2, 0.1))
        self.assertEqual(run("compare", sim, sim, "three per cent")[0], 2)
        self.assertEqual(run("compare", os.path.join(self.d, "none.json"), sim, "0.03")[0], 2)
        self.assertEqual(run("frobnicate")[0], 2)
        self.assertEqual(run("table", "no-equals-sign")[0], 2)

    def test_realtime_says_what_was_obtained_and_why_not(self):
        ok = self.write("leader.json", role("leader", sched=True, locked=True))
        refused = self.write("follower.json", role("follower", sched=False, locked=False))
        code, out = run("realtime", ok, refused)
        self.assertEqual(code, 0, out)
        self.assertIn("leader 0: SCHED_FIFO 80: yes; locked memory: yes", out)
        self.assertIn("follower 0: SCHED_FIFO 80: no (sched_setscheduler: Operation not permitted)", out)
        self.assertIn("locked memory: no (mlockall: Cannot allocate memory)", out)
        old = self.write("old.json", {"role": "leader"})  # a program without the report
        self.assertEqual(run("realtime", ok, old)[0], 1)

    def test_table_has_one_column_per_run(self):
        for sub in ("a", "b"):
            os.mkdir(os.path.join(self.d, sub))
            for r in ("leader", "follower", "channel"):
                self.write(f"{sub}/{r}.json", role(r, sched=sub == "a", locked=True))
        code, out = run("table", f"containers={self.d}/a", f"host={self.d}/b")
        self.assertEqual(code, 0, out)
        self.assertIn("| | containers | host |", out)
        self.assertIn("| leader period jitter p99 (µs) | 300.0 | 300.0 |", out)
        self.assertIn("| leader measured one-way delay p50 (ms) | 0.100 | 0.100 |", out)
        self.assertIn("| channel: SCHED_FIFO / locked memory | yes / yes | no / yes |", out)


if __name__ == "__main__":
    unittest.main()
