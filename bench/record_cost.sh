#!/usr/bin/env bash
# bench/record_cost.sh: what a recorder (`teleop record`, docs/recording.md) costs a running
# deployment (issue 25, "Cost"). A benchmark, not a test: it prints the figures and writes
# OUT/results.json and OUT/results.md.
#
# For each pair count N it runs `teleop run CONFIG --pairs N` REPS times without a recorder
# and REPS times with one beside it (`teleop record --pair 0..N-1`, started 1 s before and
# stopped with SIGINT after the run), alternating (none, with, none, with, ...) on fresh
# domains, so that both see the same machine. From each run: the endpoints' loop period
# jitter (p50, p99, p99.9, max of <role>.json "period_jitter_us", as bench/runtime_bench.sh
# reads it); from each recorder: its CPU (utime + stime of /proc/PID/stat, over the run's
# window) and the recording's bytes per second (file size over the run's --duration).
# The figures (ratios with/without) are computed by bench/record_cost_report.py.
# Not measured here: view clients (`teleop view`), which come with that command.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ARGS="$*"
DURATION=20
PAIRS="1 4"
REPS=2
OUT=""
BIN="${TELEOP_BUILD:-$ROOT/build}/bin"
CONFIG="$ROOT/config/paper.json"
DOMAIN_BASE=60
WAIT_LOAD=1.0
MAX_WAIT=600

usage() {
  cat <<EOF2
Usage: bench/record_cost.sh [OPTIONS]

Loop jitter with and without a recorder beside the programs, the recorder's CPU and bytes
per second, for each pair count. Writes OUT/results.{json,md}.

Options:
  --duration S     each run's --duration in s (default $DURATION)
  --pairs "LIST"   pair counts (default "$PAIRS")
  --reps N         runs per pair count and condition (default $REPS)
  --out DIR        output directory (default /tmp/teleop-record-cost-<date>)
  --bin DIR        directory of teleop and the programs (default $BIN)
  --config FILE    scenario (default config/paper.json)
  --domain N       first DDS domain; run i uses N+i (default $DOMAIN_BASE)
  --wait-load L    first wait until the 1-min load average is below L, 0 = no wait
                   (default $WAIT_LOAD)
  --max-wait S     run anyway after S s of waiting (default $MAX_WAIT)
  -h, --help       this text
CYCLONEDDS_URI is set to file://$ROOT/config/dds/loopback.xml.
EOF2
}

die() { echo "record_cost: $*" >&2; exit 2; }
while [ $# -gt 0 ]; do
  case "$1" in
    --duration) DURATION="${2:?}"; shift 2 ;;
    --pairs) PAIRS="${2:?}"; shift 2 ;;
    --reps) REPS="${2:?}"; shift 2 ;;
    --out) OUT="${2:?}"; shift 2 ;;
    --bin) BIN="${2:?}"; shift 2 ;;
    --config) CONFIG="${2:?}"; shift 2 ;;
    --domain) DOMAIN_BASE="${2:?}"; shift 2 ;;
    --wait-load) WAIT_LOAD="${2:?}"; shift 2 ;;
    --max-wait) MAX_WAIT="${2:?}"; shift 2 ;;
    -h | --help) usage; exit 0 ;;
    *) die "unknown option $1 (--help)" ;;
  esac
done
[ -x "$BIN/teleop" ] || die "$BIN/teleop not found (build first, or --bin DIR)"
[ -f "$CONFIG" ] || die "$CONFIG: no such scenario"
OUT="${OUT:-/tmp/teleop-record-cost-$(date -u +%Y%m%dT%H%M%SZ)}"
mkdir -p "$OUT"
export CYCLONEDDS_URI="file://$ROOT/config/dds/loopback.xml"

# shellcheck source=bench/load.sh
source "$(dirname "${BASH_SOURCE[0]}")/load.sh"
now_ns() { local t=${EPOCHREALTIME//[!0-9]/}; echo "${t}000"; }
# TICKS = utime + stime of process $1 in clock ticks (fields 14, 15 of /proc/PID/stat, split
# after the comm field's closing parenthesis).
proc_ticks() {
  local s f
  TICKS=""
  read -r s 2>/dev/null <"/proc/$1/stat" || return 0
  s=${s##*) }
  read -r -a f <<<"$s"
  TICKS=$(( f[11] + f[12] ))
}

LOAD_BEFORE="$(loadavg)"
wait_for_load "$WAIT_LOAD" "$MAX_WAIT" 5
LOAD_START="$(loadavg)"

# run NAME N DOMAIN RECORD(0|1): one `teleop run`, with a recorder when RECORD=1; leaves
# OUT/NAME/ (the run's files), OUT/NAME.meta.json and, with a recorder, OUT/NAME.mcap.
run_one() {
  local name=$1 n=$2 domain=$3 record=$4 rec="" p pair_args=() t0 t1 c0="" c1="" rc
  for ((p = 0; p < n; p++)); do pair_args+=(--pair "$p"); done
  if [ "$record" = 1 ]; then
    "$BIN/teleop" record --domain "$domain" "${pair_args[@]}" --out "$OUT/$name.mcap" \
      2>"$OUT/$name.record.log" &
    rec=$!
    sleep 1
  fi
  echo "-- $name: teleop run --pairs $n --duration $DURATION (domain $domain), load $(loadavg)"
  t0=$(now_ns)
  [ -n "$rec" ] && { proc_ticks "$rec"; c0=$TICKS; }
  rc=0
  "$BIN/teleop" run "$CONFIG" --pairs "$n" --duration "$DURATION" --domain "$domain" --quiet \
    --out "$OUT/$name" >"$OUT/$name.run.log" 2>&1 || rc=$?
  t1=$(now_ns)
  if [ -n "$rec" ]; then
    proc_ticks "$rec"
    c1=$TICKS
    kill -INT "$rec"
    wait "$rec" || echo "record_cost: the recorder of $name exited $?" >&2
  fi
  [ "$rc" = 0 ] || echo "record_cost: teleop run of $name exited $rc (see $OUT/$name.run.log)" >&2
  printf '{"name": "%s", "pairs": %d, "record": %d, "run_exit": %d, "window_ns": [%s, %s], "clk_tck": %d, "recorder_ticks": [%s, %s]}\n' \
    "$name" "$n" "$record" "$rc" "$t0" "$t1" "$(getconf CLK_TCK)" "${c0:-null}" "${c1:-null}" \
    >"$OUT/$name.meta.json"
}

i=0
for n in $PAIRS; do
  for ((r = 1; r <= REPS; r++)); do
    run_one "none-n$n-r$r" "$n" $((DOMAIN_BASE + i)) 0; i=$((i + 1))
    run_one "record-n$n-r$r" "$n" $((DOMAIN_BASE + i)) 1; i=$((i + 1))
  done
done
LOAD_END="$(loadavg)"

RC_OUT="$OUT" RC_PAIRS="$PAIRS" RC_REPS="$REPS" RC_DURATION="$DURATION" RC_CONFIG="$CONFIG" \
  RC_COMMAND="bench/record_cost.sh $ARGS" RC_LOAD_BEFORE="$LOAD_BEFORE" RC_LOAD_START="$LOAD_START" \
  RC_LOAD_END="$LOAD_END" python3 "$ROOT/bench/record_cost_report.py"
