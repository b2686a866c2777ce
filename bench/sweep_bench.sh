#!/usr/bin/env bash
# teleop sweep throughput (docs/results.md, "Sweep throughput"): 1000 points of the 30 s
# paper scenario with afpd_d (bench/sweep_paper_afpd_d.json) with --jobs 1 and --jobs 2, and
# the peak memory of a 100-point and the 1000-point sweep (flat: no growth per point). The
# CPU time per point (user + system) says what the wall time would be on idle cores.
#   bench/sweep_bench.sh [BUILD_DIR]     (default: build)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
teleop="${1:-$root/build}/bin/teleop"
spec="$root/bench/sweep_paper_afpd_d.json"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# run NAME JOBS [EXTRA...]: one sweep under /usr/bin/time; prints wall, points/s, peak RSS.
run() {
  local name=$1 jobs=$2
  shift 2
  /usr/bin/time -f "%e %M %U %S" -o "$work/$name.time" \
    "$teleop" sweep "$spec" --quiet --jobs "$jobs" --out "$work/$name" "$@"
  read -r wall rss user sys <"$work/$name.time"
  local points rate
  points=$("$root/scripts/json-get" "$work/$name/sweep.json" points_run)
  rate=$(LC_ALL=C printf '%.1f' "$("$root/scripts/json-get" "$work/$name/sweep.json" points_per_s)")
  local cpu_ms
  cpu_ms=$(LC_ALL=C awk -v u="$user" -v s="$sys" -v n="$points" 'BEGIN { printf "%.1f", 1e3 * (u + s) / n }')
  printf '%-8s jobs %d  points %5d  wall %7.2f s  %6s points/s  CPU %5s ms/point  peak RSS %6d KiB\n' \
    "$name" "$jobs" "$points" "$wall" "$rate" "$cpu_ms" "$rss"
}

echo "== $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) at start"
run jobs2 2
run jobs1 1
run shard10 2 --shard 1/10  # 100 of the points: the peak RSS against the whole sweep's
echo "== load average $(cut -d' ' -f1-3 /proc/loadavg) at the end"
