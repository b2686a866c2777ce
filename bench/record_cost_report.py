#!/usr/bin/env python3
"""The figures of bench/record_cost.sh: reads what its runs left in OUT (each endpoint's
<role>.json, each run's meta JSON, the recordings and the recorders' logs), prints the
table and writes OUT/results.json and OUT/results.md.

    python3 bench/record_cost_report.py      (the script passes its settings as RC_* variables)

Per pair count: the loops' period jitter (p50, p99, p99.9, max in us) over every endpoint of
every run, without and with a recorder, and the ratio with/without; the recorder's CPU
(fraction of one core over the run's window, from /proc/PID/stat) and its bytes per second
(the file's size over the run's duration), and the samples it lost.
"""
import datetime
import json
import os
import platform
import re
import statistics


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def endpoint_jitter(run_dir, pairs):
    """The period_jitter_us objects of every endpoint of one run."""
    out = []
    for p in range(pairs):
        d = run_dir if pairs == 1 else os.path.join(run_dir, "pair-%d" % p)
        for role in ("leader", "follower"):
            j = load(os.path.join(d, role + ".json"))
            if j and isinstance(j.get("period_jitter_us"), dict):
                out.append(j["period_jitter_us"])
    return out


def jitter_figures(jitters):
    if not jitters:
        return None
    pick = lambda k: [float(j[k]) for j in jitters if k in j]
    return {
        "endpoints": len(jitters),
        "p50_median": statistics.median(pick("p50")),
        "p99_median": statistics.median(pick("p99")),
        "p99_worst": max(pick("p99")),
        "p999_worst": max(pick("p999")),
        "max_worst": max(pick("max")),
    }


def recorder_figures(out, name, meta, duration):
    t0, t1 = meta["window_ns"]
    c0, c1 = meta["recorder_ticks"]
    cpu = None
    if c0 is not None and c1 is not None and t1 > t0:
        cpu = (c1 - c0) / meta["clk_tck"] / ((t1 - t0) * 1e-9)
    path = os.path.join(out, name + ".mcap")
    size = os.path.getsize(path) if os.path.exists(path) else 0
    lost = received = None
    try:
        with open(os.path.join(out, name + ".record.log")) as f:
            m = re.search(r"(\d+) of (\d+) received samples lost", f.read())
        if m:
            lost, received = int(m.group(1)), int(m.group(2))
    except OSError:
        pass
    return {"cpu_core_fraction": cpu, "bytes": size, "bytes_per_s": size / duration,
            "received": received, "lost": lost}


def ratio(a, b):
    return None if not a or b is None else b / a


def figures(out, pairs_list, reps, duration):
    result = []
    for n in pairs_list:
        row = {"pairs": n}
        for cond in ("none", "record"):
            jit, recs = [], []
            for r in range(1, reps + 1):
                name = "%s-n%d-r%d" % (cond, n, r)
                meta = load(os.path.join(out, name + ".meta.json"))
                if meta is None:
                    continue
                jit += endpoint_jitter(os.path.join(out, name), n)
                if cond == "record":
                    recs.append(recorder_figures(out, name, meta, duration))
            row[cond] = jitter_figures(jit)
            if cond == "record":
                row["recorder"] = recs
        a, b = row.get("none"), row.get("record")
        row["ratio"] = {k: ratio(a[k], b[k]) for k in a if k != "endpoints"} if a and b else None
        result.append(row)
    return result


def fmt(v, f="%.1f"):
    return "-" if v is None else f % v


def markdown(env, rows):
    lines = [
        "Machine: %s, %d CPUs; %s UTC; load average before %s, at start %s, at end %s."
        % (platform.node(), os.cpu_count(), env["date"], env["load_before"], env["load_start"],
           env["load_end"]),
        "Command: `%s` (%s s per run, %s runs per condition)." % (env["command"], env["duration"],
                                                               env["reps"]),
        "",
        "| pairs | recorder | endpoints | jitter p50 (median) | p99 (median) | p99 (worst) "
        "| p99.9 (worst) | max (worst) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        for cond in ("none", "record"):
            j = r.get(cond)
            if not j:
                continue
            lines.append("| %d | %s | %d | %s | %s | %s | %s | %s |" % (
                r["pairs"], "no" if cond == "none" else "yes", j["endpoints"], fmt(j["p50_median"]),
                fmt(j["p99_median"]), fmt(j["p99_worst"]), fmt(j["p999_worst"]),
                fmt(j["max_worst"])))
        q = r.get("ratio")
        if q:
            lines.append("| %d | ratio | | %s | %s | %s | %s | %s |" % (
                r["pairs"], fmt(q["p50_median"], "%.2f"), fmt(q["p99_median"], "%.2f"),
                fmt(q["p99_worst"], "%.2f"), fmt(q["p999_worst"], "%.2f"),
                fmt(q["max_worst"], "%.2f")))
    lines += ["", "| pairs | run | recorder CPU (% of a core) | bytes/s | samples received | lost |",
              "|---|---|---|---|---|---|"]
    for r in rows:
        for i, x in enumerate(r.get("recorder", []), 1):
            cpu = None if x["cpu_core_fraction"] is None else 100 * x["cpu_core_fraction"]
            lines.append("| %d | %d | %s | %s | %s | %s |" % (
                r["pairs"], i, fmt(cpu, "%.1f"), fmt(x["bytes_per_s"], "%.0f"),
                fmt(x["received"], "%d"), fmt(x["lost"], "%d")))
    lines.append("")
    lines.append("Jitter in us (the endpoints' wake-up lateness, <role>.json period_jitter_us); "
                 "ratio = with recorder / without. View clients (`teleop view`) not measured here.")
    return "\n".join(lines) + "\n"


def main():
    out = os.environ["RC_OUT"]
    pairs_list = [int(p) for p in os.environ.get("RC_PAIRS", "1").split()]
    reps = int(os.environ.get("RC_REPS", "1"))
    duration = float(os.environ.get("RC_DURATION", "20"))
    env = {
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M"),
        "command": os.environ.get("RC_COMMAND", "bench/record_cost.sh"),
        "config": os.environ.get("RC_CONFIG", ""),
        "duration": duration, "reps": reps,
        "load_before": os.environ.get("RC_LOAD_BEFORE", ""),
        "load_start": os.environ.get("RC_LOAD_START", ""),
        "load_end": os.environ.get("RC_LOAD_END", ""),
    }
    rows = figures(out, pairs_list, reps, duration)
    with open(os.path.join(out, "results.json"), "w") as f:
        json.dump({"env": env, "rows": rows}, f, indent=1)
    md = markdown(env, rows)
    with open(os.path.join(out, "results.md"), "w") as f:
        f.write(md)
    print(md, end="")
    print("wrote %s/results.json and results.md" % out)


if __name__ == "__main__":
    main()
