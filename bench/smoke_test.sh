#!/usr/bin/env bash
# ctest runtime_bench_smoke: bench/runtime_bench.sh end to end in its shortest form (1 pair,
# 3 s runs, 1 s of ddsperf and relay probe, no floor loop), then checks that results.json
# holds every figure the docs quote. Timing values are not judged: a benchmark's MISS is a
# figure, not a failure. Usage: bench/smoke_test.sh BIN_DIR OUT_DIR
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="${1:?BIN_DIR}"
OUT="${2:?OUT_DIR}"
rm -rf "$OUT"
"$ROOT/bench/runtime_bench.sh" --bin "$BIN" --duration 3 --pairs 1 --ddsperf-duration 1 \
  --floor-duration 0 --wait-load 0 --domain 100 --ddsperf-domain 110 --out "$OUT"
# The probe must have found Cyclone's receive threads to make real-time. Where the system
# refuses SCHED_FIFO (no CAP_SYS_NICE, a cgroup without real-time budget, as in a fresh
# container) that part cannot be checked: the rest is, then the test is skipped (exit 77)
# with the reason.
if grep -l "no DDS receive thread found" "$OUT"/relay/*.log; then
  echo "runtime_bench smoke: relay_probe ran without real-time receive threads" >&2
  exit 1
fi
REFUSED=$(grep -h -m1 "refused for the DDS receive threads" "$OUT"/relay/*.log | head -1 || true)
python3 - "$OUT/results.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
def need(cond, what):
    if not cond:
        sys.exit(f"runtime_bench smoke: {what}")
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
need(p and p["samples"] >= 1000 and 0 < p["p50_us"] <= p["p99_us"] <= p["max_us"], "relay probe figures")
need(r["runs"]["zero"]["1"] is not None, "zero-delay run")
print("runtime_bench smoke: ok")
PY
if [ -n "$REFUSED" ]; then
  echo "runtime_bench smoke: skipped: SCHED_FIFO is refused here ($REFUSED); every figure was" \
       "checked, the real-time receive threads could not be"
  exit 77
fi
