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
python3 "$ROOT/bench/check_results.py" "$OUT/results.json"
if [ -n "$REFUSED" ]; then
  echo "runtime_bench smoke: skipped: SCHED_FIFO is refused here ($REFUSED); every figure was" \
       "checked, the real-time receive threads could not be"
  exit 77
fi
