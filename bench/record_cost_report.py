#!/usr/bin/env python3
"""The figures of bench/record_cost.sh: reads what its runs left in OUT (each endpoint's
<role>.json, each run's meta JSON, the recordings, the recorders' logs, the view clients'
results and the timer floor's JSON), prints the tables and writes OUT/results.json and
OUT/results.md.

    python3 bench/record_cost_report.py      (the script passes its settings as RC_* variables)

Per pair count and condition (none; record: a recorder; view: a recorder and `teleop view`
with its clients): the loops' period jitter (p50, p99, p99.9, max in us) over every endpoint
of every run, and the ratio to "none"; the platform's timer floor measured before each rep;
the 1-min load average at each run's start. Per run with side processes: the recorder's and
the view server's CPU (fraction of one core over the run's window, from /proc/PID/stat), the
clients' CPU, the recording's bytes per second (the file's size over the run's duration), the
samples the recorder lost and the messages per second the clients decoded.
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


def cpu_fraction(meta, i):
    """Process i of the run's side processes (0 recorder, 1 view server, 2.. clients): its
    share of one core over the window, None when unknown."""
    t0, t1 = meta["window_ns"]
    ticks = meta.get("ticks")
    if ticks is None:  # meta files of the recorder-only script
        ticks = [[meta["recorder_ticks"][0]], [meta["recorder_ticks"][1]]]
    if len(ticks[0]) <= i or len(ticks[1]) <= i or t1 <= t0:
        return None
    c0, c1 = ticks[0][i], ticks[1][i]
    if c0 is None or c1 is None:
        return None
    return (c1 - c0) / meta["clk_tck"] / ((t1 - t0) * 1e-9)


def client_figures(out, name, duration):
    """What the view clients of one run decoded: messages per second and errors, per client."""
    clients = []
    for c in range(1, 65):
        doc = load(os.path.join(out, "%s.client%d.json" % (name, c)))
        if doc is None:
            break
        msgs = sum(t["messages"] for t in doc.get("topics", {}).values())
        byts = sum(t["bytes"] for t in doc.get("topics", {}).values())
        clients.append({"messages_per_s": msgs / duration, "bytes_per_s": byts / duration,
                        "decode_errors": doc.get("decode_errors", 0)})
    return clients


def state_share(log, run_dir):
    """The state samples the recorder received (its exit report's rows of the state topics)
    over those the channel counted (channel.json: what each side sent, received + upstream_lost,
    and what it forwarded, both directions): below 1 when DDS dropped samples for the
    recorder alone (a best-effort reader that waited for the CPU)."""
    channel = load(os.path.join(run_dir, "channel.json"))
    rows = re.findall(r"^teleop record: (/\S+)\s+(\d+)\s+\d+\s+\d+$", log, re.M)
    got = sum(int(n) for topic, n in rows if "/state" in topic)
    if not channel or not rows:
        return None
    want = sum(channel[d]["received"] + channel[d].get("upstream_lost", 0) + channel[d]["forwarded"]
               for d in ("forward", "backward"))
    return got / want if want else None


def side_figures(out, name, meta, duration):
    """The recorder's figures, and with a view its server's and clients'."""
    path = os.path.join(out, name + ".mcap")
    size = os.path.getsize(path) if os.path.exists(path) else 0
    lost = received = share = None
    try:
        with open(os.path.join(out, name + ".record.log")) as f:
            log = f.read()
        m = re.search(r"(\d+) of (\d+) received samples lost", log)
        if m:
            lost, received = int(m.group(1)), int(m.group(2))
        share = state_share(log, os.path.join(out, name))
    except OSError:
        pass
    r = {"cpu_core_fraction": cpu_fraction(meta, 0), "bytes": size,
         "bytes_per_s": size / duration, "received": received, "lost": lost,
         "state_share": share, "load": meta.get("load")}
    if meta.get("mode") in ("view", "viewrt"):
        clients = client_figures(out, name, duration)
        r["view_cpu_core_fraction"] = cpu_fraction(meta, 1)
        cpus = [cpu_fraction(meta, 2 + i) for i in range(len(clients))]
        r["clients_cpu_core_fraction"] = None if None in cpus else sum(cpus)
        r["clients"] = clients
    return r


def floor_figures(out, n, reps):
    """bench/sleep_floor before each rep: median p50 and p99, worst p99.9 and max."""
    docs = [load(os.path.join(out, "floor-n%d-r%d.json" % (n, r))) for r in range(1, reps + 1)]
    docs = [d for d in docs if d]
    if not docs:
        return None
    return {"runs": len(docs), "p50_median": statistics.median(d["p50"] for d in docs),
            "p99_median": statistics.median(d["p99"] for d in docs),
            "p999_worst": max(d["p999"] for d in docs), "max_worst": max(d["max"] for d in docs)}


def ratio(a, b):
    return None if not a or b is None else b / a


MODES = ("none", "record", "view", "viewrt")


def figures(out, pairs_list, reps, duration):
    result = []
    for n in pairs_list:
        row = {"pairs": n, "floor": floor_figures(out, n, reps), "loads": {}}
        for cond in MODES:
            jit, sides, loads = [], [], []
            for r in range(1, reps + 1):
                name = "%s-n%d-r%d" % (cond, n, r)
                meta = load(os.path.join(out, name + ".meta.json"))
                if meta is None:
                    continue
                jit += endpoint_jitter(os.path.join(out, name), n)
                loads.append(meta.get("load"))
                if cond != "none":
                    sides.append(side_figures(out, name, meta, duration))
            row[cond] = jitter_figures(jit)
            row["loads"][cond] = loads
            if cond == "record":
                row["recorder"] = sides
            elif cond == "view":
                row["viewed"] = sides
            elif cond == "viewrt":
                row["viewed_rt"] = sides
        a = row.get("none")
        for cond in MODES[1:]:
            b = row.get(cond)
            row["ratio_" + cond] = (
                {k: ratio(a[k], b[k]) for k in a if k != "endpoints"} if a and b else None)
        row["ratio"] = row["ratio_record"]
        result.append(row)
    return result


def fmt(v, f="%.1f"):
    return "-" if v is None else f % v


LABEL = {"none": "none", "record": "recorder", "view": "recorder + view",
         "viewrt": "recorder (SCHED_FIFO %s) + view" % os.environ.get("RC_RECORDER_PRIORITY", "P")}


def jitter_lines(rows):
    lines = [
        "| pairs | beside the run | endpoints | jitter p50 (median) | p99 (median) | p99 (worst) "
        "| p99.9 (worst) | max (worst) | load (1 min) at the runs |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    keys = ("p50_median", "p99_median", "p99_worst", "p999_worst", "max_worst")
    for r in rows:
        f = r.get("floor")
        if f:
            lines.append("| %d | timer floor (%d × sleep_floor) | | %s | %s | | %s | %s | |" % (
                r["pairs"], f["runs"], fmt(f["p50_median"]), fmt(f["p99_median"]),
                fmt(f["p999_worst"]), fmt(f["max_worst"])))
        for cond in MODES:
            j = r.get(cond)
            if not j:
                continue
            loads = [x.split()[0] for x in r["loads"].get(cond, []) if x]
            lines.append("| %d | %s | %d | %s | %s |" % (
                r["pairs"], LABEL[cond], j["endpoints"],
                " | ".join(fmt(j[k]) for k in keys), ", ".join(loads)))
        for cond in MODES[1:]:
            q = r.get("ratio_" + cond)
            if q:
                lines.append("| %d | **ratio** %s / none | | %s | |" % (
                    r["pairs"], LABEL[cond], " | ".join(fmt(q[k], "%.2f") for k in keys)))
    return lines


def side_lines(rows):
    lines = ["| pairs | beside the run | run | recorder CPU (% of a core) | bytes/s | samples "
             "received | of the channel's (state) | lost in its queue | view server CPU "
             "| clients' CPU | messages/s per client |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    pct = lambda v: None if v is None else 100 * v
    for r in rows:
        for cond, key in (("record", "recorder"), ("view", "viewed"), ("viewrt", "viewed_rt")):
            for i, x in enumerate(r.get(key) or [], 1):
                per_client = ", ".join("%.0f" % c["messages_per_s"] for c in x.get("clients", []))
                lines.append("| %d | %s | %d | %s | %s | %s | %s | %s | %s | %s | %s |" % (
                    r["pairs"], LABEL[cond], i, fmt(pct(x["cpu_core_fraction"])),
                    fmt(x["bytes_per_s"], "%.0f"), fmt(x["received"], "%d"),
                    fmt(pct(x.get("state_share")), "%.1f %%"),
                    fmt(x["lost"], "%d"), fmt(pct(x.get("view_cpu_core_fraction"))),
                    fmt(pct(x.get("clients_cpu_core_fraction"))), per_client or "-"))
    return lines


def markdown(env, rows):
    lines = [
        "Machine: %s, %d CPUs; %s UTC; load average before %s, at start %s, at end %s."
        % (platform.node(), os.cpu_count(), env["date"], env["load_before"], env["load_start"],
           env["load_end"]),
        "Command: `%s` (%s s per run, %s runs per condition, %s view clients)."
        % (env["command"], env["duration"], env["reps"], env.get("views", "-")),
        "",
    ]
    lines += jitter_lines(rows) + [""] + side_lines(rows)
    errors = sum(c["decode_errors"] for r in rows
                 for x in (r.get("viewed") or []) + (r.get("viewed_rt") or [])
                 for c in x.get("clients", []))
    if errors:
        lines.append("")
        lines.append("The view clients failed to decode %d messages." % errors)
    lines.append("")
    lines.append("Jitter in us (the endpoints' wake-up lateness, <role>.json period_jitter_us; "
                 "the floor: bench/sleep_floor's lateness); ratio = with / none.")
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
        "duration": duration, "reps": reps, "views": os.environ.get("RC_VIEWS", "0"),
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
