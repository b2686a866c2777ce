#!/usr/bin/env bash
# bench/soak.sh: memory of a long distributed run (issue 22, item 9). Runs `teleop run` (the
# three programs on this machine, default config/paper.json with the LTE delay profile in
# both directions) for --duration s, samples each program's memory from /proc/PID/status
# every --interval s into OUT/rss.csv, and lets bench/soak_report.py compute, per program, the
# resident set at the end of the warm-up and at the end, and the slope after the warm-up
# (least squares, kB/min), into OUT/report.txt and OUT/report.json. A benchmark: it exits 0
# when the run and the report completed (a slope over --max-slope is printed as GROWS, a
# figure, not a failure). docs/results.md, "Memory over a long run".
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

DURATION=3600
INTERVAL=10
WARMUP=300
MAX_SLOPE=1.0
OUT=""
BIN="${TELEOP_BUILD:-$ROOT/build}/bin"
CONFIG="$ROOT/config/paper.json"
SETS=()
DEFAULT_SETS=(--set "delay.forward=@$ROOT/config/profiles/lte.json"
  --set "delay.backward=@$ROOT/config/profiles/lte.json")
RUN_ARGS=()

usage() {
  cat <<EOF
Usage: bench/soak.sh [OPTIONS] [-- TELEOP RUN ARGS...]

Runs teleop run CONFIG for a long time and samples the resident memory of teleop-leader,
teleop-follower and teleop-channel every INTERVAL s; reports, per program, the RSS at the
end of the warm-up and at the end and the slope after the warm-up in kB/min.

Options:
  --duration S     run time in s (default $DURATION)
  --interval S     sampling period in s (default $INTERVAL)
  --warmup S       start-up time left out of the slope (default $WARMUP)
  --max-slope K    kB/min above which a program is reported as GROWS (default $MAX_SLOPE)
  --config FILE    scenario (default config/paper.json)
  --set K=V        a config override for teleop run (repeatable; default: the LTE profile
                   in both directions, delay.forward/backward=@config/profiles/lte.json)
  --bin DIR        the built programs (default: build/bin)
  --out DIR        output directory (default: out/soak); emptied first
  -h, --help       this text
Arguments after -- go to teleop run as they are (e.g. --transport fastdds).

Output: OUT/rss.csv (t_s,role,pid,vm_rss_kb,rss_anon_kb,rss_file_kb,vm_size_kb,threads),
OUT/report.txt, OUT/report.json, OUT/run/ (teleop run's directory, its logs).
Exit codes: 0 done, 1 the run (teleop run's exit code; the report is still written) or the
report failed, 2 bad command line.
EOF
}

die_usage() { echo "soak: $*" >&2; echo "soak: see --help" >&2; exit 2; }
number() { [[ "$2" =~ ^[0-9]+(\.[0-9]+)?$ ]] || die_usage "$1: a number, got '$2'"; }
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --duration|--interval|--warmup|--max-slope|--config|--set|--bin|--out)
      [ $# -ge 2 ] || die_usage "$1 needs a value" ;;&
    --duration) number "$1" "$2"; DURATION=$2; shift 2 ;;
    --interval) number "$1" "$2"; INTERVAL=$2; shift 2 ;;
    --warmup) number "$1" "$2"; WARMUP=$2; shift 2 ;;
    --max-slope) number "$1" "$2"; MAX_SLOPE=$2; shift 2 ;;
    --config) CONFIG=$2; shift 2 ;;
    --set) SETS+=(--set "$2"); shift 2 ;;
    --bin) BIN=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --) shift; RUN_ARGS=("$@"); break ;;
    *) die_usage "unknown argument $1" ;;
  esac
done
[ -x "$BIN/teleop" ] || die_usage "--bin: no teleop in $BIN (build first)"
[ -r "$CONFIG" ] || die_usage "--config: cannot read $CONFIG"
[ ${#SETS[@]} -gt 0 ] || SETS=("${DEFAULT_SETS[@]}")
OUT=${OUT:-$ROOT/out/soak}
mkdir -p "$OUT" || die_usage "--out: cannot create $OUT"
find "$OUT" -mindepth 1 -maxdepth 1 -exec rm -rf {} +

# shellcheck source=scripts/lib.sh
source "$ROOT/scripts/lib.sh"  # CYCLONEDDS_URI / TELEOP_FASTDDS_PROFILES: loopback

# sample T PID ROLE: one CSV row from /proc/PID/status (nothing if the process is gone).
sample() {
  local status
  status=$(cat "/proc/$2/status" 2>/dev/null) || return 0
  awk -v t="$1" -v pid="$2" -v role="$3" '
    $1 == "VmRSS:" { rss = $2 } $1 == "RssAnon:" { anon = $2 } $1 == "RssFile:" { file = $2 }
    $1 == "VmSize:" { vsz = $2 } $1 == "Threads:" { thr = $2 }
    END { if (rss != "") print t "," role "," pid "," rss "," anon "," file "," vsz "," thr }
  ' <<<"$status"
}

echo "soak: teleop run $(basename "$CONFIG") for $DURATION s, RSS every $INTERVAL s -> $OUT/rss.csv"
T0=$(date +%s.%N)
"$BIN/teleop" run "$CONFIG" --duration "$DURATION" --out "$OUT/run" --quiet "${SETS[@]}" \
  "${RUN_ARGS[@]}" >"$OUT/run.log" 2>&1 &
RUN_PID=$!
trap 'kill -INT "$RUN_PID" 2>/dev/null; wait "$RUN_PID"; exit 130' INT TERM
echo "t_s,role,pid,vm_rss_kb,rss_anon_kb,rss_file_kb,vm_size_kb,threads" >"$OUT/rss.csv"
while kill -0 "$RUN_PID" 2>/dev/null; do
  t=$(awk -v a="$T0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
  for pid in $(pgrep -P "$RUN_PID" || true); do
    role=$(cat "/proc/$pid/comm" 2>/dev/null) || continue
    case "$role" in
      teleop-leader|teleop-follower|teleop-channel) sample "$t" "$pid" "${role#teleop-}" >>"$OUT/rss.csv" ;;
    esac
  done
  sleep "$INTERVAL"
done
RC=0
wait "$RUN_PID" || RC=$?
trap - INT TERM
# The memory figures also when the run failed (e.g. a duplicate peer on the domain): the
# samples are what they are; the exit code says the run failed.
python3 "$ROOT/bench/soak_report.py" "$OUT/rss.csv" --warmup "$WARMUP" --end "$DURATION" \
  --max-slope "$MAX_SLOPE" --json "$OUT/report.json" | tee "$OUT/report.txt"
if [ "$RC" -ne 0 ]; then
  tail -5 "$OUT/run.log" >&2
  echo "soak: teleop run exited $RC (log: $OUT/run.log)" >&2
  exit 1
fi
