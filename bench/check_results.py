#!/usr/bin/env python3
"""ctest runtime_bench_smoke's check of bench/runtime_bench.sh's results.json: every
figure the docs quote is there and well formed. Timing values are not judged (a
benchmark's MISS is a figure, not a failure).

  bench/check_results.py RESULTS_JSON     prints "runtime_bench smoke: ok" or exits 1
"""

import json
import sys


def problems(r):
    found = []

    def need(cond, what):
        if not cond:
            found.append(what)

    row = r["table"][0]
    need(row["pairs"] == 1, "no 1-pair row")
    for k in ("p50", "p99", "p999", "max"):
        need(row["jitter_worst_us"][k] >= 0, f"jitter {k}")
    need(row["release_worst_us"]["p99"] >= 0, "release error p99")
    need(row["latency_p50_us"] > 0, "latency p50")
    d = r["ddsperf"]["rate1k"]
    need(d and abs(d["rtt_p50_us"] - 2 * d["printed_half_rtt_p50_us"]) < 1e-9,
         "ddsperf round trip is not twice the printed half round trip")
    p = r["relay_probe_us"]
    need(p and p["samples"] >= 1000 and 0 < p["p50_us"] <= p["p99_us"] <= p["max_us"],
         "relay probe figures")
    need(r["runs"]["zero"]["1"] is not None, "zero-delay run")
    return found


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    with open(argv[1], encoding="utf-8") as f:
        found = problems(json.load(f))
    for what in found:
        print(f"runtime_bench smoke: {what}", file=sys.stderr)
    if not found:
        print("runtime_bench smoke: ok")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
