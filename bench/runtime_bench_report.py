#!/usr/bin/env python3
"""The figures of bench/runtime_bench.sh: reads what the runs left in OUT (each program's
JSON and CSV, the ddsperf logs, the relay probe's and the sleep floor's JSON), prints the
table with PASS/MISS against the targets, and writes OUT/results.json and OUT/results.md.

    python3 bench/runtime_bench_report.py        (the script passes everything as RB_* variables)

RB_OUT, RB_PAIRS, RB_SKIP_ZERO, RB_DURATION, RB_CONFIG, RB_COMMAND, RB_LOAD_BEFORE,
RB_LOAD_START, RB_LOAD_END, RB_SPIN and RB_CPUS are the benchmark's settings; see the
script's --help. Tested by bench/test_runtime_bench_report.py on a synthetic run.
"""
import csv
import datetime
import json
import os
import platform
import re
import statistics
import sys

# The targets of the runtime's performance issue (docs/results.md).
JIT_P99, JIT_P999, REL_P99, LAT_RATIO = 100.0, 500.0, 200.0, 1.5


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def verdict(ok):
    return "n/a" if ok is None else ("PASS" if ok else "MISS")


def cpu(meta):
    """CPU per process as a fraction of one core over the run's steady window."""
    tck = meta["clk_tck"]
    wall = (meta["window_ns"][1] - meta["window_ns"][0]) * 1e-9
    procs = {}
    for p in meta["processes"]:
        a, b = p["ticks_a"], p["ticks_b"]
        w = (p["t_b_ns"] - p["t_a_ns"]) * 1e-9 if a is not None and b is not None else 0
        procs[p["name"]] = (b - a) / tck / w if w > 0.5 else None
    ma, mb = meta["machine_ticks"]["a"], meta["machine_ticks"]["b"]
    total = mb[2] - ma[2]
    ncpu = os.cpu_count() or 1
    machine_cores = ncpu * (mb[0] - ma[0]) / total if total > 0 else None
    steal_cores = ncpu * (mb[1] - ma[1]) / total if total > 0 else None
    return wall, procs, machine_cores, steal_cores


def mean(xs):
    xs = [x for x in xs if x is not None]
    return sum(xs) / len(xs) if xs else None


def exact_one_way_us(csv_path):
    """The measured one-way delay of every newly received sample (rx_seq changed), in µs."""
    vals = []
    try:
        with open(csv_path, newline="") as f:
            r = csv.reader(f)
            head = next(r)
            i_d, i_s = head.index("d_fwd") if "d_fwd" in head else head.index("d_bwd"), head.index("rx_seq")
            prev = None
            for row in r:
                s = row[i_s]
                if s != prev and float(s) >= 0:
                    vals.append(float(row[i_d]) * 1e6)
                prev = s
    except (OSError, ValueError, StopIteration):
        pass
    return vals


def analyse(out, kind, n):
    """The figures of one run set, OUT/runs/<kind>-n<n>, or None if it did not run."""
    d = os.path.join(out, "runs", f"{kind}-n{n}")
    meta = load(os.path.join(d, "meta.json"))
    if meta is None:
        return None
    wall, procs, machine_cores, steal_cores = cpu(meta)
    res = {"kind": kind, "pairs": n, "dir": d, "domain": meta["domain"],
           "load_before": meta["load_before"], "load_after": meta["load_after"],
           "exit_codes": {p["name"]: p["exit"] for p in meta["processes"]},
           "cpu_window_s": wall, "endpoints": {}, "warnings": []}
    for name, rc in res["exit_codes"].items():
        if rc != 0:
            try:
                with open(os.path.join(d, "logs", f"{name}.log")) as f:
                    tail = " / ".join(l.strip() for l in f.readlines()[-2:])
            except OSError:
                tail = ""
            sig = f" (signal {rc - 128})" if rc > 128 else ""
            res["warnings"].append(f"{name} exited with {rc}{sig}: {tail}")
    for role in ("leader", "follower"):
        eps = []
        for i in range(n):
            j = load(os.path.join(d, f"{role}-{i}", f"{role}.json"))
            if j is None:
                res["warnings"].append(f"{role}-{i}: no {role}.json")
                continue
            if j.get("first_tick", 0) != 0:
                res["warnings"].append(f"{role}-{i}: started late, first_tick {j['first_tick']}")
            e = {"pair": i, "period_jitter_us": j["period_jitter_us"], "overruns": j["overruns"],
                 "ticks": j["ticks"],
                 "rejected": j["rejected"]["total"], "samples_received": j["samples_received"],
                 "safe_hold_entries": j["safe_hold_entries"], "mode_at_end": j["mode_at_end"],
                 "one_way_s": j["measured_delay_s"]["one_way"], "cpu": procs.get(f"{role}-{i}"),
                 # µs from wake-up to the end of the tick (absent in older programs' files).
                 "tick_work_us": j.get("tick_work_us")}
            eps.append(e)
        res["endpoints"][role] = eps
        jit = [e["period_jitter_us"] for e in eps]
        res[role] = {
            "jitter_worst_us": {k: max(x[k] for x in jit) for k in ("p50", "p99", "p999", "max")} if jit else None,
            "jitter_median_us": {k: statistics.median(x[k] for x in jit) for k in ("p50", "p99", "p999", "max")} if jit else None,
            "overruns_total": sum(e["overruns"] for e in eps),
            "safe_hold_entries_total": sum(e["safe_hold_entries"] for e in eps),
            # Share of the remote's samples that reached this side (1 = one per tick).
            "samples_received_share": mean(e["samples_received"] / e["ticks"] for e in eps if e["ticks"]),
            "cpu_mean": mean(e["cpu"] for e in eps),
            "cpu_max": max((e["cpu"] for e in eps if e["cpu"] is not None), default=None),
            "tick_work_worst_us": ({k: max(e["tick_work_us"][k] for e in eps) for k in ("p50", "p99", "p999", "max")}
                                   if eps and all(e["tick_work_us"] for e in eps) else None),
        }
    all_jit = [e["period_jitter_us"] for r in ("leader", "follower") for e in res["endpoints"][r]]
    if all_jit:
        w = {k: max(x[k] for x in all_jit) for k in ("p50", "p99", "p999", "max")}
        res["jitter_worst_us"] = w
        res["jitter_pass"] = w["p99"] < JIT_P99 and w["p999"] < JIT_P999
        res["endpoints_meeting_jitter"] = sum(1 for x in all_jit if x["p99"] < JIT_P99 and x["p999"] < JIT_P999)
        res["endpoints_total"] = len(all_jit)
    ch = load(os.path.join(d, "channel", "channel.json"))
    if ch is not None:
        rel = {dname: ch[dname]["release_error_us"] for dname in ("forward", "backward")}
        res["channel"] = {
            "release_error_us": rel,
            "release_error_worst_us": {k: max(rel[x][k] for x in rel) for k in ("p50", "p99", "max")},
            "overruns": ch["overruns"],
            "counters": {dname: {k: ch[dname][k] for k in ("received", "forwarded", "dropped", "overflow", "queue_depth")}
                         for dname in ("forward", "backward")},
            "per_pair_release_p99_us": {pid: max(v["forward"]["release_error_us"]["p99"], v["backward"]["release_error_us"]["p99"])
                                        for pid, v in ch.get("per_pair", {}).items()},
            "cpu": procs.get("channel"),
        }
        res["release_pass"] = res["channel"]["release_error_worst_us"]["p99"] < REL_P99
    else:
        res["warnings"].append("channel: no channel.json")
    ours = [v for v in procs.values() if v is not None]
    res["cpu_all_processes"] = sum(ours) if ours else None
    res["cpu_machine_busy_cores"] = machine_cores
    res["cpu_machine_steal_cores"] = steal_cores
    res["cpu_others_cores"] = (machine_cores - sum(ours)) if machine_cores is not None and ours else None
    # Latency: the follower's measured one-way delay (leader -> channel -> follower).
    f_exact, l_exact = [], []
    for i in range(n):
        f_exact += exact_one_way_us(os.path.join(d, f"follower-{i}", "follower.csv"))
        l_exact += exact_one_way_us(os.path.join(d, f"leader-{i}", "leader.csv"))
    fj = [e["one_way_s"] for e in res["endpoints"]["follower"] if e["one_way_s"].get("count")]
    res["latency"] = {
        "forward_p50_us": statistics.median(f_exact) if f_exact else None,
        "forward_p99_us": sorted(f_exact)[int(0.99 * (len(f_exact) - 1))] if f_exact else None,
        "forward_samples": len(f_exact),
        "forward_p50_hist_us_worst_pair": max(x["p50"] for x in fj) * 1e6 if fj else None,
        "backward_p50_us": statistics.median(l_exact) if l_exact else None,
    }
    return res


# ddsperf's "ping" lines give, per second, statistics of HALF the round trip: its pong
# handler records (t_now - t_ping_sent) / 2 (src/tools/ddsperf/ddsperf.c, process_pong ->
# update_roundtrip; in Debian's 0.10.2 binary the sub/shr 63/add/sar sequence before the
# pongstat lock). The round trip is twice the printed figure.
def ddsperf(out, name):
    path = os.path.join(out, "ddsperf", f"{name}-ping.txt")
    rx = re.compile(r"size (\d+) mean ([\d.]+)us min ([\d.]+)us 50% ([\d.]+)us 90% ([\d.]+)us "
                    r"99% ([\d.]+)us max ([\d.]+)us cnt (\d+)")
    secs = []
    try:
        with open(path) as f:
            for line in f:
                m = rx.search(line)
                if m:
                    secs.append({"size": int(m[1]), "mean": float(m[2]), "p50": float(m[4]),
                                 "p99": float(m[6]), "max": float(m[7]), "cnt": int(m[8])})
    except OSError:
        return None
    if len(secs) > 2:
        secs = secs[1:]  # the first second includes discovery and warm-up
    if not secs:
        return None
    half_p50 = statistics.median(s["p50"] for s in secs)
    return {"file": path, "seconds": len(secs), "size": secs[0]["size"],
            "printed_half_rtt_p50_us": half_p50,
            "rtt_p50_us": 2.0 * half_p50,
            "rtt_p99_us_median_of_seconds": 2.0 * statistics.median(s["p99"] for s in secs),
            "rtt_max_us": 2.0 * max(s["max"] for s in secs),
            "roundtrips": sum(s["cnt"] for s in secs)}


def f0(x):
    return "-" if x is None else f"{x:.0f}"


def f1(x):
    return "-" if x is None else f"{x:.1f}"


def pct(x):
    return "-" if x is None else f"{100 * x:.1f}"


def text_table(h, rs):
    w = [max(len(h[i]), *(len(r[i]) for r in rs)) if rs else len(h[i]) for i in range(len(h))]
    s = ["  ".join(h[i].ljust(w[i]) for i in range(len(h)))]
    s += ["  ".join(r[i].ljust(w[i]) for i in range(len(h))) for r in rs]
    return "\n".join(s)


def md_table(h, rs):
    s = ["| " + " | ".join(h) + " |", "|" + "---|" * len(h)]
    s += ["| " + " | ".join(r) + " |" for r in rs]
    return "\n".join(s)



def main(env):
    """Reads the runs of env["RB_OUT"]; returns the summary it wrote to results.json."""
    out = env["RB_OUT"]
    pairs = [int(x) for x in env["RB_PAIRS"].split()]
    skip_zero = env["RB_SKIP_ZERO"] == "1"
    runs = {"paper": {}, "zero": {}}
    for n in pairs:
        runs["paper"][n] = analyse(out, "paper", n)
        if not skip_zero:
            runs["zero"][n] = analyse(out, "zero", n)
    dp = {"rate1k": ddsperf(out, "rate1k"), "b2b": ddsperf(out, "b2b")}
    relay = load(os.path.join(out, "relay", "sink.json"))
    floor = load(os.path.join(out, "floor", "floor.json"))
    floor_spin = load(os.path.join(out, "floor", "floor-spin.json"))
    ref = dp["rate1k"]["rtt_p50_us"] if dp["rate1k"] else None

    rows = []
    for n in pairs:
        p, z = runs["paper"][n], runs["zero"].get(n)
        if p is None:
            continue
        lat = z["latency"]["forward_p50_us"] if z else None
        row = {
            "pairs": n,
            "jitter_worst_us": p.get("jitter_worst_us"),
            "jitter_p99_pass": p["jitter_worst_us"]["p99"] < JIT_P99 if p.get("jitter_worst_us") else None,
            "jitter_p999_pass": p["jitter_worst_us"]["p999"] < JIT_P999 if p.get("jitter_worst_us") else None,
            "endpoints_meeting_jitter": f'{p.get("endpoints_meeting_jitter")}/{p.get("endpoints_total")}',
            "release_worst_us": p["channel"]["release_error_worst_us"] if "channel" in p else None,
            "release_pass": p.get("release_pass"),
            "cpu_leader": p["leader"]["cpu_mean"], "cpu_follower": p["follower"]["cpu_mean"],
            "cpu_channel": p["channel"]["cpu"] if "channel" in p else None,
            "cpu_all": p["cpu_all_processes"], "cpu_machine": p["cpu_machine_busy_cores"],
            "cpu_steal": p["cpu_machine_steal_cores"],
            "latency_p50_us": lat,
            "latency_pass": (lat <= LAT_RATIO * ref) if lat is not None and ref else None,
            "overruns": p["leader"]["overruns_total"] + p["follower"]["overruns_total"],
        }
        rows.append(row)


    head = ["pairs", "jitter p50/p99/p99.9/max µs", "p99<100", "p99.9<500", "ok endpoints",
            "release p50/p99/max µs", "p99<200", "CPU % leader/follower/channel", "CPU % all (machine)",
            "latency p50 µs", "≤1.5×RTT"]
    table = []
    for r in rows:
        j, rel = r["jitter_worst_us"], r["release_worst_us"]
        table.append([
            str(r["pairs"]),
            "-" if j is None else f'{f0(j["p50"])}/{f0(j["p99"])}/{f0(j["p999"])}/{f0(j["max"])}',
            verdict(r["jitter_p99_pass"]), verdict(r["jitter_p999_pass"]), r["endpoints_meeting_jitter"],
            "-" if rel is None else f'{f0(rel["p50"])}/{f0(rel["p99"])}/{f0(rel["max"])}',
            verdict(r["release_pass"]),
            f'{pct(r["cpu_leader"])}/{pct(r["cpu_follower"])}/{pct(r["cpu_channel"])}',
            f'{pct(r["cpu_all"])} ({pct(r["cpu_machine"])})',
            f1(r["latency_p50_us"]), verdict(r["latency_pass"]),
        ])

    lat1 = rows[0]["latency_p50_us"] if rows else None
    lines = []
    if dp["rate1k"]:
        lines.append(f'ddsperf round trip p50: {dp["rate1k"]["rtt_p50_us"]:.1f} µs (ping 1 kHz, {dp["rate1k"]["size"]} B; '
                     f'2 × the {dp["rate1k"]["printed_half_rtt_p50_us"]:.1f} µs ddsperf prints; '
                     f'1.5× = {1.5 * dp["rate1k"]["rtt_p50_us"]:.1f} µs)'
                     + (f'; back-to-back ping, {dp["b2b"]["size"]} B: {dp["b2b"]["rtt_p50_us"]:.1f} µs' if dp["b2b"] else ""))
    if relay:
        lines.append(f'bare relay (relay_probe: source → relay → sink on the project\'s transport, 1 kHz, SCHED_FIFO '
                     f'{relay["rt_priority"]}, receive threads {relay.get("rx_priority", relay["rt_priority"])}): one-way p50/p90/p99 {relay["p50_us"]:.1f}/{relay["p90_us"]:.1f}/'
                     f'{relay["p99_us"]:.1f} µs over {relay["samples"]} samples'
                     + (f' = {relay["p50_us"] / ref:.2f} × ddsperf RTT p50' if ref else ""))
    if lat1 is not None and ref:
        lines.append(f'latency leader → channel → follower p50, 0 delay, {rows[0]["pairs"]} pair(s): {lat1:.1f} µs '
                     f'= {lat1 / ref:.2f} × ddsperf RTT p50 → {verdict(lat1 <= LAT_RATIO * ref)}'
                     + (f'; {lat1 / relay["p50_us"]:.2f} × the bare relay' if relay else ""))
    if floor:
        lines.append(f'bare clock_nanosleep loop (1 kHz, SCHED_FIFO {floor["priority"]}, slack 1 ns), lateness '
                     f'p50/p99/p99.9/max: {floor["p50"]:.0f}/{floor["p99"]:.0f}/{floor["p999"]:.0f}/{floor["max"]:.0f} µs'
                     + (f'; with a nice-19 busy loop per CPU (no idle vCPU): {floor_spin["p50"]:.0f}/{floor_spin["p99"]:.0f}/'
                        f'{floor_spin["p999"]:.0f}/{floor_spin["max"]:.0f} µs' if floor_spin else ""))
    if env["RB_SPIN"] == "1":
        lines.append("--spin: a nice-19 busy loop per CPU ran during the runs (machine CPU is not meaningful)")
    if env.get("RB_CPUS"):
        lines.append(f'--cpus {env["RB_CPUS"]}: every process ran under taskset -c {env["RB_CPUS"]}')

    # Details of every run, for the markdown.
    detail_head = ["run", "pairs", "leader jitter p50/p99/p99.9/max µs (worst)", "follower jitter (worst)",
                   "overruns L+F", "release fwd p50/p99/max µs", "release bwd", "CPU % L/F/ch (mean)",
                   "others+steal cores", "fwd delay p50 µs", "rx share L/F", "safe-holds", "load before"]
    detail = []
    for kind in ("paper", "zero"):
        for n in pairs:
            r = runs[kind].get(n)
            if r is None:
                continue
            jl, jf = r["leader"]["jitter_worst_us"], r["follower"]["jitter_worst_us"]
            fmt = lambda j: "-" if j is None else f'{f0(j["p50"])}/{f0(j["p99"])}/{f0(j["p999"])}/{f0(j["max"])}'
            rel = r.get("channel", {}).get("release_error_us")
            fr = lambda x: f'{f0(x["p50"])}/{f0(x["p99"])}/{f0(x["max"])}'
            detail.append([kind, str(n), fmt(jl), fmt(jf),
                           str(r["leader"]["overruns_total"] + r["follower"]["overruns_total"]),
                           fr(rel["forward"]) if rel else "-", fr(rel["backward"]) if rel else "-",
                           f'{pct(r["leader"]["cpu_mean"])}/{pct(r["follower"]["cpu_mean"])}/{pct(r.get("channel", {}).get("cpu"))}',
                           f'{f1(r["cpu_others_cores"])}+{f1(r["cpu_machine_steal_cores"])}',
                           f1(r["latency"]["forward_p50_us"]),
                           f'{pct(r["leader"]["samples_received_share"])}/{pct(r["follower"]["samples_received_share"])} %',
                           str(r["leader"]["safe_hold_entries_total"] + r["follower"]["safe_hold_entries_total"]),
                           r["load_before"]])


    # --panda: the Franka cutting experiment (KDL, 7 joints) beside the 2-link arm's paper-n1,
    # one pair each, run one after the other: overruns, tick cost, jitter, CPU.
    phead = ["run", "overruns L/F", "tick work p50/p99/p99.9/max µs L", "tick work F",
             "jitter p99/p99.9 µs L/F", "CPU % L/F", "safe-holds", "load before"]
    ptable, prows = [], []
    if env.get("RB_PANDA") == "1":
        runs["panda"] = {1: analyse(out, "panda", 1)}
        for label, r in (("2-link paper (paper-n1)", runs["paper"].get(1)),
                         ("Panda cutting (panda-n1)", runs["panda"][1])):
            if r is None:
                continue
            tw = lambda role: r[role]["tick_work_worst_us"]
            fw = lambda t: "-" if t is None else f'{f0(t["p50"])}/{f0(t["p99"])}/{f0(t["p999"])}/{f0(t["max"])}'
            jl, jf = r["leader"]["jitter_worst_us"], r["follower"]["jitter_worst_us"]
            pr = {"run": label, "overruns_leader": r["leader"]["overruns_total"],
                  "overruns_follower": r["follower"]["overruns_total"],
                  "tick_work_leader_us": tw("leader"), "tick_work_follower_us": tw("follower"),
                  "jitter_leader_us": jl, "jitter_follower_us": jf,
                  "cpu_leader": r["leader"]["cpu_mean"], "cpu_follower": r["follower"]["cpu_mean"],
                  "safe_holds": r["leader"]["safe_hold_entries_total"] + r["follower"]["safe_hold_entries_total"],
                  "load_before": r["load_before"]}
            prows.append(pr)
            ptable.append([label, f'{pr["overruns_leader"]}/{pr["overruns_follower"]}',
                           fw(pr["tick_work_leader_us"]), fw(pr["tick_work_follower_us"]),
                           "-" if jl is None or jf is None else
                           f'{f0(jl["p99"])}/{f0(jl["p999"])} / {f0(jf["p99"])}/{f0(jf["p999"])}',
                           f'{pct(pr["cpu_leader"])}/{pct(pr["cpu_follower"])}', str(pr["safe_holds"]),
                           pr["load_before"]])

    # The transport mixes (--transports; docs/transport.md): one pair, zero delay each.
    xhead = ["leader:channel:follower", "latency p50 µs", "latency p99 µs", "p50 / ddsperf RTT p50",
             "CPU % leader/channel/follower", "overruns L+F", "safe-holds"]
    xtable, xrows = [], []
    for t in env.get("RB_TRANSPORTS", "").split():
        r = analyse(out, "xport-" + t.replace(":", "-"), 1)
        runs.setdefault("xport", {})[t] = r
        if r is None:
            continue
        lat = r["latency"]
        xr = {"transports": t, "latency_p50_us": lat["forward_p50_us"], "latency_p99_us": lat["forward_p99_us"],
              "ratio_to_ddsperf_rtt_p50": lat["forward_p50_us"] / ref if lat["forward_p50_us"] and ref else None,
              "cpu_leader": r["leader"]["cpu_mean"], "cpu_channel": r.get("channel", {}).get("cpu"),
              "cpu_follower": r["follower"]["cpu_mean"],
              "overruns": r["leader"]["overruns_total"] + r["follower"]["overruns_total"],
              "safe_holds": r["leader"]["safe_hold_entries_total"] + r["follower"]["safe_hold_entries_total"]}
        xrows.append(xr)
        xtable.append([t, f1(xr["latency_p50_us"]), f1(xr["latency_p99_us"]),
                       "-" if xr["ratio_to_ddsperf_rtt_p50"] is None else f'{xr["ratio_to_ddsperf_rtt_p50"]:.2f}',
                       f'{pct(xr["cpu_leader"])}/{pct(xr["cpu_channel"])}/{pct(xr["cpu_follower"])}',
                       str(xr["overruns"]), str(xr["safe_holds"])])

    print()
    print(text_table(head, table))
    for l in lines:
        print(l)
    print()
    print(text_table(detail_head, detail))
    if xtable:
        print()
        print(text_table(xhead, xtable))
    if ptable:
        print()
        print(text_table(phead, ptable))
    warnings = [f'{k}-n{n}: {w}' for k in runs for n, r in runs[k].items() if r for w in r["warnings"]]
    for w in warnings:
        print("warning:", w)

    try:
        cpu_model = next(l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name"))
    except (OSError, StopIteration):
        cpu_model = platform.processor()
    machine = {"cpu": cpu_model, "cpus": os.cpu_count(), "kernel": platform.release(),
               "hostname": platform.node()}
    summary = {
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "command": env["RB_COMMAND"], "config": env["RB_CONFIG"],
        "duration_s": float(env["RB_DURATION"]), "machine": machine,
        "load_average": {"before_waiting": env["RB_LOAD_BEFORE"], "start": env["RB_LOAD_START"],
                         "end": env["RB_LOAD_END"]},
        "targets": {"jitter_p99_us": JIT_P99, "jitter_p999_us": JIT_P999, "release_p99_us": REL_P99,
                    "latency_over_ddsperf_rtt_p50": LAT_RATIO},
        "table": rows, "ddsperf": dp, "relay_probe_us": relay, "sleep_floor_us": floor, "sleep_floor_spin_us": floor_spin,
        "spin": env["RB_SPIN"] == "1", "cpus": env.get("RB_CPUS") or None,
        "latency_ratio_to_ddsperf": (lat1 / ref) if lat1 is not None and ref else None,
        "transports": xrows,
        "panda": prows, "panda_config": env.get("RB_PANDA_CONFIG") if env.get("RB_PANDA") == "1" else None,
        "runs": {k: {str(n): r for n, r in v.items()} for k, v in runs.items()},
        "warnings": warnings,
    }
    with open(os.path.join(out, "results.json"), "w") as f:
        json.dump(summary, f, indent=1)
    with open(os.path.join(out, "results.md"), "w") as f:
        f.write(f'Date {summary["date"]}, {machine["cpus"]} × {machine["cpu"]}, kernel {machine["kernel"]}; '
                f'load average at start {summary["load_average"]["start"]}, at the end {summary["load_average"]["end"]}.\n\n')
        f.write("```\n" + summary["command"] + "\n```\n\n")
        f.write("Worst endpoint (leaders and followers) and worst channel direction of the `paper` runs; "
                "latency from the `zero` runs; CPU in % of one core, over the steady part of the run.\n\n")
        f.write(md_table(head, table) + "\n\n")
        for l in lines:
            f.write(f"- {l}\n")
        f.write("\nEvery run:\n\n" + md_table(detail_head, detail) + "\n")
        if xtable:
            f.write("\nTransports (one pair, zero delay; latency = the follower's measured one-way delay "
                    "leader → channel → follower; CPU over the steady part of the run):\n\n"
                    + md_table(xhead, xtable) + "\n")
        if ptable:
            f.write("\nThe Franka cutting experiment (KDL, 7 joints) beside the 2-link arm, one pair each "
                    "(tick work: µs from the wake-up to the end of the tick's integration, worst endpoint):\n\n"
                    + md_table(phead, ptable) + "\n")
        for w in warnings:
            f.write(f"\n- warning: {w}")
        f.write("\n")
    print(f"\nwrote {out}/results.json and {out}/results.md")
    return summary


if __name__ == "__main__":
    main(os.environ)
    sys.exit(0)
