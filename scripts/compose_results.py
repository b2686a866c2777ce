#!/usr/bin/env python3
"""What scripts/compose-demo reads out of a run's JSON files (docs/deploy.md, "docker-compose
demos"). Subcommands:

  compare RUN_SUMMARY SIM_SUMMARY TOL
      The rms tracking errors of a merged run (teleop merge's summary.json) against
      `teleop sim` on the same scenario: ok/FAIL per metric, exit 1 if one is off by more
      than TOL (relative).
  realtime ROLE_JSON...
      Per program: whether SCHED_FIFO and locked memory were obtained (the "realtime"
      object of <role>.json), with the reason when not; exit 1 if a file has no such object.
  table LABEL=DIR...
      A Markdown table, one column per run folder (leader.json, follower.json,
      channel.json in it): the period jitter of the two loops, the measured one-way delay,
      the channel's release error, and what real time each program obtained.

Exit codes: 0 ok, 1 a check failed, 2 bad command line or unreadable file.
"""
import json
import sys

METRICS = ("rms_tracking_error", "rms_delayed_tracking_error")


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        print(f"compose_results: {path}: {e}", file=sys.stderr)
        sys.exit(2)


def controllers(summary, path):
    c = summary.get("controllers")
    if not isinstance(c, dict) or not c:
        print(f"compose_results: {path}: no \"controllers\" object", file=sys.stderr)
        sys.exit(2)
    return c


def compare(run_path, sim_path, tol_text):
    try:
        tol = float(tol_text)
    except ValueError:
        print(f"compose_results: compare: TOL must be a number, got '{tol_text}'", file=sys.stderr)
        return 2
    run = controllers(load(run_path), run_path)
    sim = controllers(load(sim_path), sim_path)
    fails = 0
    for name, r in run.items():
        if name not in sim:
            print(f"  FAIL  controller {name} of {run_path} is not in {sim_path}")
            fails += 1
            continue
        for m in METRICS:
            a, b = r.get(m), sim[name].get(m)
            ok = isinstance(a, (int, float)) and isinstance(b, (int, float)) and b > 0 \
                and abs(a - b) <= tol * b
            comparable = isinstance(a, (int, float)) and isinstance(b, (int, float)) and b > 0
            rel = f"{(a - b) / b * 100:+.2f} %" if comparable else "n/a"
            print(f"  {'ok  ' if ok else 'FAIL'}  {name} {m} = {a} rad, teleop sim {b} rad "
                  f"({rel}, allowed ±{tol * 100:g} %)")
            fails += 0 if ok else 1
    return 1 if fails else 0


def yes_no(ok, why):
    return "yes" if ok else f"no ({why})"


def realtime(paths):
    missing = 0
    for p in paths:
        j = load(p)
        rt = j.get("realtime")
        who = j.get("role", p) + (f" {j['pair']}" if "pair" in j and j.get("role") != "channel" else "")
        if not isinstance(rt, dict):
            print(f"  FAIL  {who}: no \"realtime\" object in {p}")
            missing += 1
            continue
        print(f"  {who}: SCHED_FIFO {rt.get('requested_priority')}: "
              f"{yes_no(rt.get('sched_fifo'), rt.get('sched_fifo_error'))}; locked memory: "
              f"{yes_no(rt.get('memory_locked'), rt.get('memory_lock_error'))}; "
              f"DDS receive threads promoted: {rt.get('receive_threads_promoted')}")
    return 1 if missing else 0


def get(d, *keys):
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return d


def fmt(x, scale=1.0, digits=1):
    return "–" if not isinstance(x, (int, float)) else f"{x * scale:.{digits}f}"


def table(args):
    cols = []
    for a in args:
        if "=" not in a:
            print(f"compose_results: table: expected LABEL=DIR, got '{a}'", file=sys.stderr)
            return 2
        label, d = a.split("=", 1)
        cols.append((label, {r: load(f"{d}/{r}.json") for r in ("leader", "follower", "channel")}))
    rows = []
    for r in ("leader", "follower"):
        for k in ("p50", "p99", "p999", "max"):
            rows.append((f"{r} period jitter {k} (µs)",
                         [fmt(get(c[r], "period_jitter_us", k)) for _, c in cols]))
    for r in ("leader", "follower"):
        for k in ("p50", "p99"):
            rows.append((f"{r} measured one-way delay {k} (ms)",
                         [fmt(get(c[r], "measured_delay_s", "one_way", k), 1e3, 3) for _, c in cols]))
    for d in ("forward", "backward"):
        rows.append((f"channel {d} release error p99 (µs)",
                     [fmt(get(c["channel"], d, "release_error_us", "p99")) for _, c in cols]))
    for r in ("leader", "follower", "channel"):
        rows.append((f"{r}: SCHED_FIFO / locked memory",
                     [f"{'yes' if get(c[r], 'realtime', 'sched_fifo') else 'no'} / "
                      f"{'yes' if get(c[r], 'realtime', 'memory_locked') else 'no'}" for _, c in cols]))
    print("| | " + " | ".join(label for label, _ in cols) + " |")
    print("|---|" + "---:|" * len(cols))
    for name, vals in rows:
        print(f"| {name} | " + " | ".join(vals) + " |")
    return 0


def main(argv):
    if len(argv) < 2 or argv[1] in ("-h", "--help"):
        print(__doc__)
        return 0 if len(argv) >= 2 else 2
    cmd, rest = argv[1], argv[2:]
    if cmd == "compare" and len(rest) == 3:
        return compare(*rest)
    if cmd == "realtime" and rest:
        return realtime(rest)
    if cmd == "table" and rest:
        return table(rest)
    print(f"compose_results: bad command line: {' '.join(argv[1:])} (see --help)", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
