#!/usr/bin/env bash
# bench/record_cost.sh: what a recorder (`teleop record`, docs/recording.md) and a live view
# (`teleop view` with two Foxglove clients, docs/view.md) cost a running deployment (issue 25,
# "Cost"). A benchmark, not a test: it prints the figures and writes OUT/results.json and
# OUT/results.md.
#
# For each pair count N it runs `teleop run CONFIG --pairs N` REPS times in each of three
# conditions, alternating (none, record, view, none, record, view, ...) on fresh domains, so
# that all see the same machine: "none" alone; "record" with `teleop record --pair 0..N-1`
# beside it (started 1 s before, stopped with SIGINT after the run); "view" with that recorder
# and a `teleop view` server (default --rate) with VIEWS clients (bench/view_load_client.mjs:
# @foxglove/ws-protocol's FoxgloveClient subscribed to every channel, each message decoded);
# with --recorder-priority P a fourth, "viewrt": the view condition with the recorder under
# SCHED_FIFO P.
# Before each rep of a pair count, the platform's timer floor: bench/sleep_floor, a bare
# clock_nanosleep loop at 1 kHz with the endpoints' settings (docs/results.md, "Machine").
# From each run: the endpoints' wake-up lateness (p50, p99, p99.9, max of <role>.json
# "period_jitter_us", as bench/runtime_bench.sh reads it) and the load average; from each
# recorder and view server: its CPU (utime + stime of /proc/PID/stat over the run's window),
# the recording's bytes per second (file size over the run's --duration), the clients' CPU and
# what they received. The figures (ratios to "none") come from bench/record_cost_report.py.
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
VIEWS=2
RECORDER_PRIORITY=0
FLOOR_DURATION=10
NODE_MODULES="${TELEOP_BUILD:-$ROOT/build}/js/node_modules"

usage() {
  cat <<EOF2
Usage: bench/record_cost.sh [OPTIONS]

Loop jitter with nothing, a recorder, and a recorder plus `teleop view` with VIEWS clients
beside the programs; the recorder's and the server's CPU and the bytes per second, for each
pair count, beside the platform's timer floor. Writes OUT/results.{json,md}.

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
  --views N        view clients in the "view" condition; 0 = no "view" condition (default $VIEWS)
  --recorder-priority P  a fourth condition, "viewrt": the view condition with the recorder
                   under SCHED_FIFO P (chrt; below the endpoints' 80); 0 = none (default)
  --node-modules D the npm packages of tests/js (default $NODE_MODULES: ctest's mcap_npm_ci)
  --floor-duration S  the bare clock_nanosleep loop before each rep, 0 = none (default $FLOOR_DURATION)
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
    --views) VIEWS="${2:?}"; shift 2 ;;
    --recorder-priority) RECORDER_PRIORITY="${2:?}"; shift 2 ;;
    --node-modules) NODE_MODULES="${2:?}"; shift 2 ;;
    --floor-duration) FLOOR_DURATION="${2:?}"; shift 2 ;;
    -h | --help) usage; exit 0 ;;
    *) die "unknown option $1 (--help)" ;;
  esac
done
[ -x "$BIN/teleop" ] || die "$BIN/teleop not found (build first, or --bin DIR)"
[ -f "$CONFIG" ] || die "$CONFIG: no such scenario"
[[ "$VIEWS" =~ ^[0-9]+$ ]] || die "--views: a count"
[[ "$RECORDER_PRIORITY" =~ ^[0-9]+$ ]] && [ "$RECORDER_PRIORITY" -le 99 ] ||
  die "--recorder-priority: 0..99"
if [ "$VIEWS" -gt 0 ]; then
  command -v node >/dev/null || die "node not installed: --views 0 to measure without view clients"
  [ -d "$NODE_MODULES/@foxglove/ws-protocol" ] ||
    die "$NODE_MODULES lacks @foxglove/ws-protocol (ctest -R mcap_npm_ci, or --node-modules DIR)"
  export NODE_PATH="$NODE_MODULES"
fi
[ "$FLOOR_DURATION" = 0 ] || [ -x "$BIN/sleep_floor" ] || die "$BIN/sleep_floor not found (--floor-duration 0)"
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

# start_view NAME DOMAIN PAIR_ARGS...: a `teleop view` server on a free port and VIEWS clients
# subscribed to everything; sets VIEW (its pid) and CLIENTS (theirs).
start_view() {
  local name=$1 domain=$2 port="" c
  shift 2
  "$BIN/teleop" view --domain "$domain" "$@" --port 0 2>"$OUT/$name.view.log" &
  VIEW=$!
  for _ in $(seq 100); do
    port=$(sed -n 's|.*at ws://127.0.0.1:\([0-9]*\) .*|\1|p' "$OUT/$name.view.log")
    [ -n "$port" ] && break
    sleep 0.1
  done
  [ -n "$port" ] || echo "record_cost: the view server of $name said no port" >&2
  CLIENTS=()
  for ((c = 1; c <= VIEWS; c++)); do
    node "$ROOT/bench/view_load_client.mjs" "ws://127.0.0.1:$port" "$OUT/$name.client$c.json" \
      2>"$OUT/$name.client$c.log" &
    CLIENTS+=($!)
  done
}

# The clock ticks (utime + stime) of each pid, space-separated ("null" for one gone).
ticks_of() {
  local p out=""
  for p in "$@"; do proc_ticks "$p"; out+="${TICKS:-null} "; done
  echo "${out% }"
}

# run NAME N DOMAIN MODE(none|record|view|viewrt): one `teleop run`, with a recorder (record,
# view, viewrt: under SCHED_FIFO RECORDER_PRIORITY)
# and a view server with its clients (view, viewrt); leaves OUT/NAME/ (the run's files),
# OUT/NAME.meta.json and, with a recorder, OUT/NAME.mcap.
run_one() {
  local name=$1 n=$2 domain=$3 mode=$4 rec="" p pair_args=() t0 t1 rc load
  local side=() c0="" c1="" c
  VIEW="" CLIENTS=()
  for ((p = 0; p < n; p++)); do pair_args+=(--pair "$p"); done
  local prio=()
  [ "$mode" = viewrt ] && prio=(chrt -f "$RECORDER_PRIORITY")
  if [ "$mode" != none ]; then
    "${prio[@]}" "$BIN/teleop" record --domain "$domain" "${pair_args[@]}" --out "$OUT/$name.mcap" \
      2>"$OUT/$name.record.log" &
    rec=$!
    side+=("$rec")
  fi
  if [ "$mode" = view ] || [ "$mode" = viewrt ]; then
    start_view "$name" "$domain" "${pair_args[@]}"
    side+=("$VIEW" "${CLIENTS[@]}")
  fi
  [ "$mode" = none ] || sleep 1
  load="$(loadavg)"
  echo "-- $name: teleop run --pairs $n --duration $DURATION (domain $domain), load $load"
  t0=$(now_ns)
  [ ${#side[@]} -eq 0 ] || c0=$(ticks_of "${side[@]}")
  rc=0
  "$BIN/teleop" run "$CONFIG" --pairs "$n" --duration "$DURATION" --domain "$domain" --quiet \
    --out "$OUT/$name" >"$OUT/$name.run.log" 2>&1 || rc=$?
  t1=$(now_ns)
  [ ${#side[@]} -eq 0 ] || c1=$(ticks_of "${side[@]}")
  for c in "${CLIENTS[@]}"; do kill -TERM "$c"; wait "$c" || echo "record_cost: a view client of $name exited $?" >&2; done
  if [ -n "$VIEW" ]; then
    kill -INT "$VIEW"
    wait "$VIEW" || echo "record_cost: the view server of $name exited $?" >&2
  fi
  if [ -n "$rec" ]; then
    kill -INT "$rec"
    wait "$rec" || echo "record_cost: the recorder of $name exited $?" >&2
  fi
  [ "$rc" = 0 ] || echo "record_cost: teleop run of $name exited $rc (see $OUT/$name.run.log)" >&2
  # ticks: [recorder, view server, client 1, ...] at the window's start and end.
  printf '{"name": "%s", "pairs": %d, "mode": "%s", "record": %d, "run_exit": %d, "load": "%s", "window_ns": [%s, %s], "clk_tck": %d, "ticks": [[%s], [%s]], "recorder_ticks": [%s, %s]}\n' \
    "$name" "$n" "$mode" "$([ -n "$rec" ] && echo 1 || echo 0)" "$rc" "$load" "$t0" "$t1" \
    "$(getconf CLK_TCK)" "${c0// /, }" "${c1// /, }" "$(first_or_null "$c0")" "$(first_or_null "$c1")" \
    >"$OUT/$name.meta.json"
}
first_or_null() { local a=${1:-null}; echo "${a%% *}"; }

# floor NAME: the bare clock_nanosleep loop at 1 kHz (the endpoints' priority), OUT/NAME.json.
floor() {
  [ "$FLOOR_DURATION" = 0 ] && return 0
  echo "-- $1: bench/sleep_floor $FLOOR_DURATION s, SCHED_FIFO ${RT_PRIORITY:-80}, load $(loadavg)"
  "$BIN/sleep_floor" "$FLOOR_DURATION" "${RT_PRIORITY:-80}" >"$OUT/$1.json" || rm -f "$OUT/$1.json"
}

MODES="none record"
[ "$VIEWS" -gt 0 ] && MODES+=" view"
[ "$VIEWS" -gt 0 ] && [ "$RECORDER_PRIORITY" -gt 0 ] && MODES+=" viewrt"
i=0
for n in $PAIRS; do
  for ((r = 1; r <= REPS; r++)); do
    floor "floor-n$n-r$r"
    for mode in $MODES; do
      run_one "$mode-n$n-r$r" "$n" $((DOMAIN_BASE + i)) "$mode"; i=$((i + 1))
    done
  done
done
LOAD_END="$(loadavg)"

RC_OUT="$OUT" RC_PAIRS="$PAIRS" RC_REPS="$REPS" RC_VIEWS="$VIEWS" RC_RECORDER_PRIORITY="$RECORDER_PRIORITY" RC_DURATION="$DURATION" RC_CONFIG="$CONFIG" \
  RC_COMMAND="bench/record_cost.sh $ARGS" RC_LOAD_BEFORE="$LOAD_BEFORE" RC_LOAD_START="$LOAD_START" \
  RC_LOAD_END="$LOAD_END" python3 "$ROOT/bench/record_cost_report.py"
