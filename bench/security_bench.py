#!/usr/bin/env python3
"""bench/security_bench.py: what DDS Security costs (issue 13, "Measured"; docs/results.md).

Runs `teleop run` on the paper scenario with zero delay both ways, once per mode and round:
  plain    no security
  sign     --secure --data-protection sign     (authentication, access control, RTPS and
                                                submessages signed, payload signed)
  encrypt  --secure                            (the policy: payload encrypted, docs/security.md)
and reports, per mode, the latency leader -> channel -> follower (the follower's measured
one-way delay of every newly received sample, d_fwd in follower.csv, clock_sync synchronized)
p50/p99 and the CPU of each program (utime + stime over the steady window, as a fraction of
one core). Rounds interleave the modes so that a drift of the machine's load hits all alike.
A benchmark, not a test: it prints the table and writes OUT/results.md and OUT/results.json.

  bench/security_bench.py [--duration S] [--rounds N] [--out DIR] [--bin DIR] [--modes LIST]
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ZERO = '{"type":"constant","value":0}'
MODES = {
    "plain": [],
    "sign": ["--secure", "--data-protection", "sign"],
    "encrypt": ["--secure"],
}
START_DELAY_S = 2.0  # teleop run: t = 0 two seconds after launch


def proc_children(pid):
    """{comm: pid} of the direct children of pid."""
    out = {}
    for p in os.listdir("/proc"):
        if not p.isdigit():
            continue
        try:
            with open(f"/proc/{p}/stat") as f:
                s = f.read()
        except OSError:
            continue
        comm = s[s.index("(") + 1:s.rindex(")")]
        fields = s[s.rindex(")") + 2:].split()
        if int(fields[1]) == pid:
            out[comm] = int(p)
    return out


def proc_ticks(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            s = f.read()
    except OSError:
        return None
    fields = s[s.rindex(")") + 2:].split()
    return int(fields[11]) + int(fields[12])


def one_way_us(path, column):
    vals, prev = [], None
    with open(path, newline="") as f:
        r = csv.reader(f)
        head = next(r)
        i_d, i_s = head.index(column), head.index("rx_seq")
        for row in r:
            s = row[i_s]
            if s != prev and float(s) >= 0:
                vals.append(float(row[i_d]) * 1e6)
            prev = s
    return vals


def pct(vals, p):
    if not vals:
        return None
    v = sorted(vals)
    return v[min(len(v) - 1, int(round(p / 100.0 * (len(v) - 1))))]


def run_one(args, mode, out):
    cmd = [os.path.join(args.bin, "teleop"), "run", args.config, "--duration", str(args.duration),
           "--set", "delay.forward=" + ZERO, "--set", "delay.backward=" + ZERO, "--quiet",
           "--out", out] + MODES[mode]
    log = open(os.path.join(out + ".log"), "w")
    t_launch = time.monotonic()
    p = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    # The steady window: from 1 s after t = 0 to 1 s before the end.
    time.sleep(START_DELAY_S + 1.0)
    kids = {c: pid for c, pid in proc_children(p.pid).items() if c.startswith("teleop-")}
    t0 = time.monotonic()
    a = {c: proc_ticks(pid) for c, pid in kids.items()}
    time.sleep(max(0.5, t_launch + START_DELAY_S + args.duration - 1.0 - time.monotonic()))
    t1 = time.monotonic()
    b = {c: proc_ticks(pid) for c, pid in kids.items()}
    rc = p.wait(timeout=args.duration + 60)
    log.close()
    hz = os.sysconf("SC_CLK_TCK")
    cpu = {c: (b[c] - a[c]) / hz / (t1 - t0) for c in kids if a[c] is not None and b[c] is not None}
    return rc, cpu


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--out", default="/tmp/teleop-security-bench-" + time.strftime("%Y%m%d-%H%M%S"))
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    ap.add_argument("--config", default=os.path.join(ROOT, "config", "paper.json"))
    ap.add_argument("--modes", default="plain,sign,encrypt")
    args = ap.parse_args()
    modes = args.modes.split(",")
    for m in modes:
        if m not in MODES:
            sys.exit(f"security_bench: unknown mode {m} ({', '.join(MODES)})")
    os.makedirs(args.out, exist_ok=True)
    res = {m: {"fwd": [], "bwd": [], "cpu": {}} for m in modes}
    for r in range(args.rounds):
        for m in modes:
            out = os.path.join(args.out, f"{m}-{r}")
            rc, cpu = run_one(args, m, out)
            if rc != 0:
                sys.exit(f"security_bench: teleop run ({m}) exited {rc}; see {out}.log")
            res[m]["fwd"] += one_way_us(os.path.join(out, "follower.csv"), "d_fwd")
            res[m]["bwd"] += one_way_us(os.path.join(out, "leader.csv"), "d_bwd")
            for c, v in cpu.items():
                res[m]["cpu"].setdefault(c, []).append(v)
            print(f"{m} round {r}: done", file=sys.stderr)
    rows, table = [], []
    head = ("| mode | leader → follower p50 µs | p99 µs | follower → leader p50 µs | p99 µs | "
            "CPU leader | CPU follower | CPU channel |")
    table += [head, "|" + "---|" * 8]
    for m in modes:
        x = res[m]
        cpu = {c: statistics.mean(v) for c, v in x["cpu"].items()}
        row = {"mode": m, "samples": len(x["fwd"]),
               "fwd_p50_us": pct(x["fwd"], 50), "fwd_p99_us": pct(x["fwd"], 99),
               "bwd_p50_us": pct(x["bwd"], 50), "bwd_p99_us": pct(x["bwd"], 99),
               "cpu_leader": cpu.get("teleop-leader"), "cpu_follower": cpu.get("teleop-follow"),
               "cpu_channel": cpu.get("teleop-channel")}
        # comm is cut at 15 characters: "teleop-follower" fits, keep both spellings.
        row["cpu_follower"] = cpu.get("teleop-follower", row["cpu_follower"])
        rows.append(row)
        f = lambda v, fmt: "-" if v is None else fmt % v
        table.append(f"| {m} | {f(row['fwd_p50_us'], '%.0f')} | {f(row['fwd_p99_us'], '%.0f')} | "
                     f"{f(row['bwd_p50_us'], '%.0f')} | {f(row['bwd_p99_us'], '%.0f')} | "
                     f"{f(row['cpu_leader'], '%.3f')} | {f(row['cpu_follower'], '%.3f')} | "
                     f"{f(row['cpu_channel'], '%.3f')} |")
    cmdline = "bench/security_bench.py " + " ".join(sys.argv[1:])
    text = "\n".join(table) + "\n"
    print(text)
    with open(os.path.join(args.out, "results.md"), "w") as fo:
        fo.write(f"{cmdline}\n\n{text}")
    with open(os.path.join(args.out, "results.json"), "w") as fo:
        json.dump({"command": cmdline, "duration_s": args.duration, "rounds": args.rounds,
                   "rows": rows}, fo, indent=2)


if __name__ == "__main__":
    main()
