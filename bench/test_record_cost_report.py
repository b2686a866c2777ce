#!/usr/bin/env python3
"""Tests of bench/record_cost_report.py on a synthetic OUT folder whose figures are known:
one pair and two pairs, without and with a recorder, the jitter ratios, the recorder's CPU
from its clock ticks and its bytes per second from the file's size; a run with a recorder
and a view (server and clients' CPU, the clients' messages per second) and the timer floor.

    python3 bench/test_record_cost_report.py      (a ctest: record_cost_report_test)
"""

import json
import os
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import record_cost_report  # noqa: E402


def write_json(path, doc):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(doc, f)


class RecordCostReport(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.out = self.dir.name

    def tearDown(self):
        self.dir.cleanup()

    def run_dir(self, name, pairs, record, p99):
        for p in range(pairs):
            d = os.path.join(self.out, name) if pairs == 1 else os.path.join(self.out, name,
                                                                              "pair-%d" % p)
            for role in ("leader", "follower"):
                write_json(os.path.join(d, role + ".json"), {"period_jitter_us": {
                    "p50": p99 / 2, "p99": p99, "p999": 2 * p99, "max": 10 * p99}})
        # 10 s window, 100 ticks/s: 150 ticks of CPU = 15 % of a core.
        write_json(os.path.join(self.out, name + ".meta.json"), {
            "name": name, "pairs": pairs, "record": record, "run_exit": 0,
            "window_ns": [0, 10_000_000_000], "clk_tck": 100,
            "recorder_ticks": [50, 200] if record else [None, None]})
        if record:
            with open(os.path.join(self.out, name + ".mcap"), "wb") as f:
                f.write(b"\0" * 5000)
            with open(os.path.join(self.out, name + ".record.log"), "w") as f:
                f.write("teleop record: wrote x: 9 messages in 1 chunks, 5000 bytes; "
                        "3 of 12 received samples lost (queue full or file error)\n")

    def test_ratios_cpu_and_bytes(self):
        self.run_dir("none-n1-r1", 1, 0, 40.0)
        self.run_dir("record-n1-r1", 1, 1, 60.0)
        self.run_dir("none-n2-r1", 2, 0, 100.0)
        self.run_dir("record-n2-r1", 2, 1, 100.0)
        rows = record_cost_report.figures(self.out, [1, 2], 1, 10.0)
        one, two = rows
        self.assertEqual(one["none"]["endpoints"], 2)
        self.assertEqual(two["record"]["endpoints"], 4)
        self.assertAlmostEqual(one["ratio"]["p99_median"], 1.5)
        self.assertAlmostEqual(one["ratio"]["max_worst"], 1.5)
        self.assertAlmostEqual(two["ratio"]["p999_worst"], 1.0)
        rec = one["recorder"][0]
        self.assertAlmostEqual(rec["cpu_core_fraction"], 0.15)
        self.assertAlmostEqual(rec["bytes_per_s"], 500.0)
        self.assertEqual((rec["received"], rec["lost"]), (12, 3))
        md = record_cost_report.markdown({"date": "d", "command": "c", "duration": 10, "reps": 1,
                                          "load_before": "", "load_start": "", "load_end": ""},
                                         rows)
        self.assertIn("| 1 | **ratio** recorder / none | | 1.50 | 1.50 |", md)
        self.assertIn("| 1 | recorder | 1 | 15.0 | 500 | 12 | - | 3 | - | - | - |", md)

    def test_view_condition_and_floor(self):
        self.run_dir("none-n1-r1", 1, 0, 40.0)
        self.run_dir("view-n1-r1", 1, 1, 80.0)
        # Side processes: recorder 150 ticks, server 50, clients 20 and 30 over the 10 s.
        meta = os.path.join(self.out, "view-n1-r1.meta.json")
        with open(meta) as f:
            doc = json.load(f)
        doc.update({"mode": "view", "load": "3.50 2.00 1.00",
                    "ticks": [[50, 0, 0, 10], [200, 50, 20, 40]]})
        write_json(meta, doc)
        for c, n in ((1, 1000), (2, 2000)):
            write_json(os.path.join(self.out, "view-n1-r1.client%d.json" % c), {
                "decode_errors": 0, "topics": {"/a": {"messages": n, "bytes": 10 * n}}})
        write_json(os.path.join(self.out, "floor-n1-r1.json"),
                   {"count": 9, "p50": 5.0, "p99": 9.0, "p999": 20.0, "max": 30.0})
        # The recorder got 30 of the 40 state samples the channel counted (10 sent + 10
        # forwarded per direction).
        with open(os.path.join(self.out, "view-n1-r1.record.log"), "a") as f:
            f.write("teleop record: /teleop-pair-0/teleop/leader/state      8     8     0\n"
                    "teleop record: /teleop-pair-0/teleop/leader/state/delayed  7  7  0\n"
                    "teleop record: /teleop-pair-0/teleop/follower/state   10    10     0\n"
                    "teleop record: /teleop-pair-0/teleop/follower/state/delayed 5 5 0\n"
                    "teleop record: /teleop/status                          99    99     0\n")
        side = {"received": 10, "upstream_lost": 0, "forwarded": 10}
        write_json(os.path.join(self.out, "view-n1-r1", "channel.json"),
                   {"forward": side, "backward": side})
        rows = record_cost_report.figures(self.out, [1], 1, 10.0)
        row = rows[0]
        self.assertAlmostEqual(row["viewed"][0]["state_share"], 0.75)
        self.assertAlmostEqual(row["ratio_view"]["p99_median"], 2.0)
        self.assertIsNone(row["ratio_record"])
        v = row["viewed"][0]
        self.assertAlmostEqual(v["cpu_core_fraction"], 0.15)
        self.assertAlmostEqual(v["view_cpu_core_fraction"], 0.05)
        self.assertAlmostEqual(v["clients_cpu_core_fraction"], 0.05)
        self.assertEqual([c["messages_per_s"] for c in v["clients"]], [100.0, 200.0])
        self.assertEqual(row["floor"]["p99_median"], 9.0)
        md = record_cost_report.markdown({"date": "d", "command": "c", "duration": 10, "reps": 1,
                                          "views": "2", "load_before": "", "load_start": "",
                                          "load_end": ""}, rows)
        self.assertIn("| 1 | timer floor (1 × sleep_floor) | | 5.0 | 9.0 | | 20.0 | 30.0 | |", md)
        self.assertIn("| 1 | **ratio** recorder + view / none | | 2.00 | 2.00 |", md)
        self.assertIn("| 1 | recorder + view | 2 | 40.0 | 80.0 | 80.0 | 160.0 | 800.0 | 3.50 |", md)
        self.assertIn("| 1 | recorder + view | 1 | 15.0 | 500 | 12 | 75.0 % | 3 | 5.0 | 5.0 | 100, 200 |",
                      md)
        self.assertNotIn("SCHED_FIFO", md)  # no viewrt runs: no such rows

    def test_missing_runs_give_no_ratio(self):
        self.run_dir("none-n1-r1", 1, 0, 40.0)
        rows = record_cost_report.figures(self.out, [1], 1, 10.0)
        self.assertIsNone(rows[0]["record"])
        self.assertIsNone(rows[0]["ratio"])


if __name__ == "__main__":
    unittest.main()
