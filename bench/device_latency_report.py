#!/usr/bin/env python3
"""The figures of bench/device_latency.sh: OUT/results.json and OUT/results.md.

  bench/device_latency_report.py OUT REPS

Per run: the devices' command latency (state published -> command received, µs: p50, p99,
max) from <side>-device.json, and the endpoints' wake-up lateness (period_jitter_us p50,
p99, max) from <side>.json; the ddsperf round trip at 1 kHz (runtime_bench_report.ddsperf);
the medians over the runs of each kind and the boundary's jitter as a ratio of the internal
runs'.
"""

import json
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from runtime_bench_report import ddsperf  # noqa: E402

SIDES = ("leader", "follower")


def read(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def phase_us(out, name):
    """The endpoint's deliberate wait after the device's tick, device.phase·h (µs): part of
    every command latency (docs/devices.md, "Timing")."""
    sc = read(os.path.join(out, name, "scenario.json")) or {}
    return sc.get("device", {}).get("phase", 0.5) * sc.get("control_period", 0.001) * 1e6


def run_figures(out, name):
    fig = {"load": open(os.path.join(out, name + ".load")).read().split()[0],
           "phase_us": phase_us(out, name)}
    for side in SIDES:
        ep = read(os.path.join(out, name, side + ".json"))
        if ep:
            j = ep["period_jitter_us"]
            fig[side + "_jitter"] = {k: j[k] for k in ("p50", "p99", "max")}
        dev = read(os.path.join(out, name, side + "-device.json"))
        if dev:
            lat = dev["commands"]["latency_us"]
            fig[side + "_latency"] = {k: lat.get(k) for k in ("p50", "p99", "max", "count")}
            fig[side + "_commands_accepted"] = dev["commands"]["accepted"]
    return fig


def median(runs, key, stat):
    xs = [r[key][stat] for r in runs if key in r and r[key].get(stat) is not None]
    return statistics.median(xs) if xs else None


def fmt(x):
    return "-" if x is None else f"{x:.0f}"


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    out, reps = sys.argv[1], int(sys.argv[2])
    runs = {kind: [run_figures(out, f"{kind}-{i}") for i in range(reps)]
            for kind in ("internal", "boundary")}
    dp = ddsperf(out, "rate1k")
    res = {"runs": runs, "ddsperf_rate1k": dp}
    lines = ["| figure (µs, median of runs) | internal | boundary | boundary / internal |",
             "|---|---|---|---|"]
    for side in SIDES:
        for stat in ("p50", "p99", "max"):
            a = median(runs["internal"], side + "_jitter", stat)
            b = median(runs["boundary"], side + "_jitter", stat)
            ratio = f"{b / a:.2f}" if a and b else "-"
            lines.append(f"| {side} wake-up lateness {stat} | {fmt(a)} | {fmt(b)} | {ratio} |")
    phase = statistics.median(r["phase_us"] for r in runs["boundary"])
    for side in SIDES:
        for stat in ("p50", "p99", "max"):
            b = median(runs["boundary"], side + "_latency", stat)
            net = None if b is None else b - phase
            lines.append(f"| {side} command latency {stat} (minus the phase {phase:.0f}) | | "
                         f"{fmt(b)} ({fmt(net)}) | |")
    if dp:
        lines.append(f'| ddsperf round trip p50 (1 kHz, {dp["size"]} B) | | '
                     f'{dp["rtt_p50_us"]:.0f} | |')
        lines.append(f'| ddsperf round trip p99 (median of seconds) | | '
                     f'{dp["rtt_p99_us_median_of_seconds"]:.0f} | |')
    loads = {k: [r["load"] for r in v] for k, v in runs.items()}
    lines.append("")
    lines.append(f"1-minute load average at each run's start: {loads}")
    with open(os.path.join(out, "results.json"), "w") as f:
        json.dump(res, f, indent=2)
    with open(os.path.join(out, "results.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
