#!/usr/bin/env python3
"""Tests of bench/runtime_bench_report.py on a synthetic benchmark output: one pair, a
`paper` and a `zero` run set, ddsperf logs, the relay probe and the sleep floor, with figures
chosen so every verdict and ratio is known in advance.

    python3 bench/test_runtime_bench_report.py      (a ctest: runtime_bench_report_test)
"""

import json
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import runtime_bench_report as report  # noqa: E402


def write(path, text):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)


def endpoint(role, p99, p999, one_way_p50_s=0.0):
    return {"role": role, "first_tick": 0, "ticks": 10001,
            "period_jitter_us": {"p50": 5.0, "p99": p99, "p999": p999, "max": 2 * p999},
            "overruns": 1, "rejected": {"total": 0}, "samples_received": 9001,
            "safe_hold_entries": 0, "mode_at_end": "engaged",
            "measured_delay_s": {"one_way": {"count": 10000, "p50": one_way_p50_s}}}


def channel(p99):
    d = {"received": 10000, "forwarded": 10000, "dropped": 0, "overflow": 0, "queue_depth": 0,
         "release_error_us": {"p50": 10.0, "p99": p99, "max": 3 * p99}}
    return {"overruns": 0, "forward": d, "backward": d,
            "per_pair": {"0": {"forward": d, "backward": d}}}


def meta(kind, exit_codes=(0, 0, 0)):
    # 100 ticks per second; 10 s window; the leader used 1 s of CPU (10 %), the follower 2 s
    # (20 %), the channel 0.5 s (5 %). The machine: 2 CPUs, busy 50 % of their ticks.
    window = [0, 10_000_000_000]
    procs = []
    for (name, used), rc in zip((("channel", 50), ("leader-0", 100), ("follower-0", 200)),
                                exit_codes):
        procs.append({"name": name, "pid": 1, "exit": rc, "ticks_a": 1000, "ticks_b": 1000 + used,
                      "t_a_ns": window[0], "t_b_ns": window[1]})
    return {"kind": kind, "pairs": 1, "domain": 90, "start_at_ns": 0, "load_before": "0.1",
            "load_after": "0.2", "clk_tck": 100, "window_ns": window,
            "machine_ticks": {"a": [0, 0, 0], "b": [1000, 10, 2000]}, "processes": procs}


class ReportOfASyntheticRun(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        out = self.out = self.tmp.name
        for kind, p99, p999, rel in (("paper", 80.0, 400.0, 150.0), ("zero", 300.0, 900.0, 50.0)):
            d = os.path.join(out, "runs", f"{kind}-n1")
            write(os.path.join(d, "meta.json"), json.dumps(meta(kind)))
            write(os.path.join(d, "leader-0", "leader.json"), json.dumps(endpoint("leader", p99, p999)))
            write(os.path.join(d, "follower-0", "follower.json"),
                  json.dumps(endpoint("follower", p99, p999)))
            write(os.path.join(d, "channel", "channel.json"), json.dumps(channel(rel)))
        # The zero run's follower: a new sample (rx_seq changes) on rows 1, 3, 4 with measured
        # delays 40, 60 and 50 µs; rows repeating a seq are not new samples.
        write(os.path.join(out, "runs", "zero-n1", "follower-0", "follower.csv"),
              "t,d_fwd,rx_seq\n0,0,-1\n0.001,40e-6,0\n0.002,40e-6,0\n0.003,60e-6,1\n0.004,50e-6,2\n")
        write(os.path.join(out, "runs", "zero-n1", "leader-0", "leader.csv"),
              "t,d_bwd,rx_seq\n0,0,-1\n0.001,30e-6,0\n")
        # ddsperf prints half the round trip; the first second is warm-up and is skipped.
        line = "size 12 mean {0}us min 1us 50% {0}us 90% 30us 99% {1}us max 90us cnt 1000\n"
        write(os.path.join(out, "ddsperf", "rate1k-ping.txt"),
              line.format(99, 99) + line.format(20, 40) + line.format(20, 44) + line.format(20, 42))
        write(os.path.join(out, "relay", "sink.json"),
              json.dumps({"rt_priority": 80, "p50_us": 25.0, "p90_us": 30.0, "p99_us": 45.0,
                          "samples": 9000}))
        write(os.path.join(out, "floor", "floor.json"),
              json.dumps({"count": 1000, "priority": 80, "p50": 3, "p99": 70, "p999": 200, "max": 300}))
        self.env = {"RB_OUT": out, "RB_PAIRS": "1", "RB_SKIP_ZERO": "0", "RB_DURATION": "10",
                    "RB_CONFIG": "config/paper.json", "RB_COMMAND": "bench/runtime_bench.sh --pairs 1",
                    "RB_LOAD_BEFORE": "0.1", "RB_LOAD_START": "0.1", "RB_LOAD_END": "0.3",
                    "RB_SPIN": "0", "RB_CPUS": ""}

    def tearDown(self):
        self.tmp.cleanup()

    def test_the_ddsperf_round_trip_is_twice_what_it_prints(self):
        dp = report.ddsperf(self.out, "rate1k")
        self.assertEqual(dp["seconds"], 3)  # the warm-up second dropped
        self.assertEqual(dp["printed_half_rtt_p50_us"], 20.0)
        self.assertEqual(dp["rtt_p50_us"], 40.0)
        self.assertEqual(dp["rtt_p99_us_median_of_seconds"], 84.0)
        self.assertIsNone(report.ddsperf(self.out, "missing"))

    def test_only_new_samples_count_for_the_latency(self):
        vals = report.exact_one_way_us(
            os.path.join(self.out, "runs", "zero-n1", "follower-0", "follower.csv"))
        self.assertEqual([round(v, 6) for v in vals], [40.0, 60.0, 50.0])
        self.assertEqual(report.exact_one_way_us(os.path.join(self.out, "nothing.csv")), [])

    def test_cpu_per_process_and_machine(self):
        wall, procs, machine, steal = report.cpu(meta("paper"))
        self.assertAlmostEqual(wall, 10.0)
        self.assertAlmostEqual(procs["leader-0"], 0.10)
        self.assertAlmostEqual(procs["follower-0"], 0.20)
        self.assertAlmostEqual(procs["channel"], 0.05)
        self.assertAlmostEqual(machine, (os.cpu_count() or 1) * 0.5)
        self.assertAlmostEqual(steal, (os.cpu_count() or 1) * 0.005)

    def test_verdicts_ratios_and_files(self):
        s = report.main(self.env)
        row = s["table"][0]
        self.assertTrue(row["jitter_p99_pass"])    # 80 < 100
        self.assertTrue(row["jitter_p999_pass"])   # 400 < 500
        self.assertTrue(row["release_pass"])       # 150 < 200
        self.assertEqual(row["latency_p50_us"], 50.0)  # median of 40, 60, 50
        self.assertTrue(row["latency_pass"])       # 50 ≤ 1.5 × 40
        self.assertAlmostEqual(s["latency_ratio_to_ddsperf"], 1.25)
        self.assertAlmostEqual(row["cpu_leader"], 0.10)
        self.assertEqual(row["overruns"], 2)
        self.assertEqual(s["warnings"], [])
        with open(os.path.join(self.out, "results.json")) as f:
            self.assertEqual(json.load(f)["table"][0]["latency_p50_us"], 50.0)
        with open(os.path.join(self.out, "results.md")) as f:
            md = f.read()
        self.assertIn("| 1 | 5/80/400/800 | PASS | PASS | 2/2 | 10/150/450 | PASS |", md)
        self.assertIn("bench/runtime_bench.sh --pairs 1", md)

    def test_a_miss_and_a_failed_process_are_reported(self):
        d = os.path.join(self.out, "runs", "paper-n1")
        write(os.path.join(d, "leader-0", "leader.json"), json.dumps(endpoint("leader", 120.0, 400.0)))
        write(os.path.join(d, "meta.json"), json.dumps(meta("paper", exit_codes=(0, 137, 0))))
        write(os.path.join(d, "logs", "leader-0.log"), "killed\n")
        s = report.main(self.env)
        self.assertFalse(s["table"][0]["jitter_p99_pass"])
        self.assertTrue(any("leader-0 exited with 137 (signal 9)" in w for w in s["warnings"]))

    def test_the_panda_run_beside_the_two_link_run(self):
        # --panda: panda-n1 with tick costs in the programs' JSON, paper-n1 without (older
        # programs): the table has both rows, the missing figure as "-".
        d = os.path.join(self.out, "runs", "panda-n1")
        write(os.path.join(d, "meta.json"), json.dumps(meta("panda")))
        for role, work in (("leader", 40.0), ("follower", 60.0)):
            e = endpoint(role, 90.0, 450.0)
            e["overruns"] = 3 if role == "leader" else 5
            e["tick_work_us"] = {"p50": work, "p99": 2 * work, "p999": 3 * work, "max": 4 * work}
            write(os.path.join(d, f"{role}-0", f"{role}.json"), json.dumps(e))
        write(os.path.join(d, "channel", "channel.json"), json.dumps(channel(100.0)))
        env = dict(self.env, RB_PANDA="1", RB_PANDA_CONFIG="config/experiment_panda.json")
        s = report.main(env)
        self.assertEqual([r["run"] for r in s["panda"]],
                         ["2-link paper (paper-n1)", "Panda cutting (panda-n1)"])
        two, panda = s["panda"]
        self.assertIsNone(two["tick_work_leader_us"])
        self.assertEqual((panda["overruns_leader"], panda["overruns_follower"]), (3, 5))
        self.assertEqual(panda["tick_work_follower_us"]["p99"], 120.0)
        with open(os.path.join(self.out, "results.md")) as f:
            md = f.read()
        self.assertIn("| Panda cutting (panda-n1) | 3/5 | 40/80/120/160 | 60/120/180/240 |", md)
        self.assertIn("| 2-link paper (paper-n1) | 1/1 | - | - |", md)


if __name__ == "__main__":
    unittest.main()
