#!/usr/bin/env python3
"""The figures of bench/soak.sh: per program (role), from OUT/rss.csv, the resident set
(VmRSS, and its anonymous part RssAnon) at the first sample, at the end of the warm-up, at
the last sample, the largest and smallest after the warm-up, and the least-squares slope of
each after the warm-up in kB/min.

    python3 bench/soak_report.py RSS_CSV [--warmup S] [--end S] [--max-slope K] [--json FILE]

Samples after --end s (the programs' shut-down: teleop run's duration) are left out.

A role whose VmRSS slope after the warm-up exceeds --max-slope kB/min is marked GROWS,
else FLAT. Exit 0 when every role has at least 3 samples after the warm-up, 1 otherwise
(too short a run, or a program that was not sampled). Tested by bench/test_soak_report.py.
"""
import argparse
import csv
import json
import sys

ROLES = ("leader", "follower", "channel")
COLUMNS = ("vm_rss_kb", "rss_anon_kb")


def slope_per_min(points):
    """Least-squares slope of (t_s, kB) points in kB/min; None with fewer than 2 times."""
    n = len(points)
    mt = sum(t for t, _ in points) / n
    mv = sum(v for _, v in points) / n
    den = sum((t - mt) ** 2 for t, _ in points)
    if den == 0:
        return None
    return 60.0 * sum((t - mt) * (v - mv) for t, v in points) / den


def read_samples(path, end):
    """{role: [row, ...]} in time order, each row {t_s, vm_rss_kb, rss_anon_kb} as numbers;
    rows after END s left out (None: none)."""
    samples = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            rec = {"t_s": float(row["t_s"])}
            if end is not None and rec["t_s"] > end:
                continue
            rec.update({c: int(row[c]) for c in COLUMNS})
            samples.setdefault(row["role"], []).append(rec)
    for rows in samples.values():
        rows.sort(key=lambda r: r["t_s"])
    return samples


def role_figures(rows, warmup, max_slope):
    """One role's figures, or None when fewer than 3 samples lie after the warm-up."""
    steady = [r for r in rows if r["t_s"] >= warmup]
    if len(steady) < 3:
        return None
    fig = {"samples": len(rows), "steady_samples": len(steady),
           "t_first_s": rows[0]["t_s"], "t_warm_s": steady[0]["t_s"], "t_last_s": steady[-1]["t_s"]}
    for c in COLUMNS:
        fig[c] = {"first": rows[0][c], "warm": steady[0][c], "last": steady[-1][c],
                  "max": max(r[c] for r in steady), "min": min(r[c] for r in steady),
                  "slope_kb_per_min": slope_per_min([(r["t_s"], r[c]) for r in steady])}
    fig["verdict"] = "GROWS" if fig["vm_rss_kb"]["slope_kb_per_min"] > max_slope else "FLAT"
    return fig


def table(report):
    lines = [f"RSS after a warm-up of {report['warmup_s']:g} s (GROWS above "
             f"{report['max_slope_kb_per_min']:g} kB/min):",
             f"{'role':9} {'first kB':>9} {'warm kB':>9} {'last kB':>9} {'max kB':>9} "
             f"{'slope kB/min':>13} {'anon warm':>10} {'anon last':>10} {'anon kB/min':>12}  verdict"]
    for role, fig in report["roles"].items():
        r, a = fig["vm_rss_kb"], fig["rss_anon_kb"]
        lines.append(f"{role:9} {r['first']:9d} {r['warm']:9d} {r['last']:9d} {r['max']:9d} "
                     f"{r['slope_kb_per_min']:13.2f} {a['warm']:10d} {a['last']:10d} "
                     f"{a['slope_kb_per_min']:12.2f}  {fig['verdict']}")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("--warmup", type=float, default=300.0)
    ap.add_argument("--end", type=float)
    ap.add_argument("--max-slope", type=float, default=1.0)
    ap.add_argument("--json")
    args = ap.parse_args()
    samples = read_samples(args.csv, args.end)
    report = {"warmup_s": args.warmup, "end_s": args.end, "max_slope_kb_per_min": args.max_slope, "roles": {}}
    missing = []
    for role in ROLES:
        fig = role_figures(samples.get(role, []), args.warmup, args.max_slope)
        if fig is None:
            missing.append(role)
        else:
            report["roles"][role] = fig
    print(table(report))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=2)
    if missing:
        print(f"soak report: fewer than 3 samples after the warm-up for {', '.join(missing)}",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
