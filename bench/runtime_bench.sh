#!/usr/bin/env bash
# bench/runtime_bench.sh: the distributed runtime's performance figures (issue 3,
# "Performance"). A benchmark, not a test: it prints the figures and PASS/MISS against the
# issue's targets, writes them to OUT/results.json and OUT/results.md, and exits 0 whenever
# every run completed (a MISS is a figure, not a failure).
#
# For each pair count N it runs N teleop-leader + N teleop-follower + 1 teleop-channel
# (pair ids 0..N-1, one --start-at, each process with its own --out directory) twice:
#   paper-nN  the scenario as it is (config/paper.json: 1 s ± 0.5 s sines delays), for the
#             loop period jitter, the channel's release error and the CPU per process;
#   zero-nN   the same with delay.forward = delay.backward = {"type":"constant","value":0},
#             for the added latency leader → channel → follower (the follower's measured
#             one-way delay, clock_sync synchronized).
# With --panda, right after paper-n1: panda-n1, one pair of the Franka cutting experiment
# (config/experiment_panda.json: 7 joints through KDL, the plate), for its overruns and tick
# cost (the endpoints' tick_work_us) beside the 2-link arm's under the same conditions.
# Then ddsperf (cyclonedds-tools) ping/pong on a domain of its own with the same
# CYCLONEDDS_URI: the DDS round trip the latency is compared with (ddsperf prints half the
# round trip, see below); build/bin/relay_probe, the same two hops as the runtime on the
# project's transport without the programs (source -> relay -> sink, three processes); and
# a bare clock_nanosleep loop (SCHED_FIFO, 1 ns timer slack, as the endpoints), the
# platform's wake-up floor (bench/sleep_floor.cpp). The figures are computed by
# bench/runtime_bench_report.py. Needs: the built programs and benchmarks, ddsperf, python3.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

DURATION=60
PAIRS="1 4 10"
OUT=""
BIN="${TELEOP_BUILD:-$ROOT/build}/bin"
CONFIG="$ROOT/config/paper.json"
PANDA=0
PANDA_CONFIG="$ROOT/config/experiment_panda.json"
DOMAIN_BASE=90
DDSPERF_DOMAIN=231
DDSPERF_DURATION=20
FLOOR_DURATION=20
WAIT_LOAD=1.0
MAX_WAIT=900
RT_PRIORITY=""
RX_PRIORITY=""
SPIN_US=""
SKIP_ZERO=0
SPIN=0
CPUS=""
TRANSPORTS=""
TR_LEADER=cyclonedds TR_CHANNEL=cyclonedds TR_FOLLOWER=cyclonedds

usage() {
  cat <<EOF
Usage: bench/runtime_bench.sh [OPTIONS]

Measures the distributed runtime at 1 kHz on this machine (issue 3, "Performance"):
loop period jitter per endpoint, the channel's release error, the zero-added-delay
latency leader -> channel -> follower against the ddsperf round trip, CPU per process,
for each pair count. Prints a table with PASS/MISS and writes OUT/results.{json,md}.

Options:
  --duration S          run time of each run in s (default $DURATION)
  --pairs "LIST"        pair counts, one run set each (default "$PAIRS")
  --out DIR             output directory (default /tmp/teleop-runtime-bench-<date>)
  --bin DIR             directory of teleop-leader/-follower/-channel (default $BIN)
  --config FILE         scenario (default config/paper.json)
  --domain N            first DDS domain of the runs; run i uses N+i (default $DOMAIN_BASE)
  --ddsperf-domain N    domain of the ddsperf runs, N and N+1, and of the relay probe,
                        N-1 (default $DDSPERF_DOMAIN)
  --ddsperf-duration S  length of each ddsperf ping run and of the relay probe (default
                        $DDSPERF_DURATION)
  --floor-duration S    length of the bare clock_nanosleep loop, 0 = skip (default $FLOOR_DURATION)
  --wait-load L         before starting, wait until the 1-min load average is below L,
                        0 = do not wait (default $WAIT_LOAD)
  --max-wait S          give up waiting after S s and run anyway (default $MAX_WAIT)
  --rt-priority N       passed to every program (default: the programs' own, 80)
  --rx-priority N       passed to every program and the relay probe: priority of the DDS
                        receive threads (default: the programs' own, = --rt-priority)
  --spin-us N           passed to every program: busy-wait the last N us before each
                        tick / release deadline (default: the programs' own, 0)
  --no-zero             skip the zero-delay runs (no latency figure)
  --panda               also one pair of the Franka cutting experiment (panda-n1, right
                        after paper-n1, same --duration): overruns, jitter and tick cost
                        (tick_work_us) of the Panda through KDL beside the 2-link arm's
  --panda-config FILE   the Panda scenario of --panda (default config/experiment_panda.json)
  --cpus LIST           run every program, ddsperf and the relay probe under
                        taskset -c LIST (e.g. 0: a pair's whole chain on one CPU, so that no
                        sample has to wake a thread on another, idle CPU)
  --transports "LIST"   also one zero-delay run of one pair per entry, each entry the
                        transports of leader:channel:follower (docs/transport.md), e.g.
                        "cyclonedds:cyclonedds:cyclonedds fastdds:fastdds:fastdds
                        fastdds:cyclonedds:fastdds cyclonedds:fastdds:cyclonedds": latency
                        and CPU per process side by side with ddsperf's round trip; with
                        --transports, --pairs "" runs nothing else
  --spin                diagnostic: keep one nice-19 busy loop per CPU running during
                        ddsperf and the runs, so that no vCPU goes idle (the machine CPU
                        figure is then meaningless); the bare floor loop is measured both
                        without and with busy loops in any case
  -h, --help            this text

Targets (issue 3): jitter p99 < 100 us and p99.9 < 500 us per endpoint; release error
p99 < 200 us; latency p50 <= 1.5 x ddsperf round-trip p50 (ddsperf prints half the round
trip; the script doubles it).
CYCLONEDDS_URI is always set to file://$ROOT/config/dds/loopback.xml.
EOF
}

die() { echo "runtime_bench: $*" >&2; exit 2; }

while [ $# -gt 0 ]; do
  case "$1" in
    --duration) DURATION="${2:?}"; shift 2 ;;
    --pairs) PAIRS="${2?}"; shift 2 ;;  # "" with --transports: no pair-count runs
    --out) OUT="${2:?}"; shift 2 ;;
    --bin) BIN="${2:?}"; shift 2 ;;
    --config) CONFIG="${2:?}"; shift 2 ;;
    --domain) DOMAIN_BASE="${2:?}"; shift 2 ;;
    --ddsperf-domain) DDSPERF_DOMAIN="${2:?}"; shift 2 ;;
    --ddsperf-duration) DDSPERF_DURATION="${2:?}"; shift 2 ;;
    --floor-duration) FLOOR_DURATION="${2:?}"; shift 2 ;;
    --wait-load) WAIT_LOAD="${2:?}"; shift 2 ;;
    --max-wait) MAX_WAIT="${2:?}"; shift 2 ;;
    --rt-priority) RT_PRIORITY="${2:?}"; shift 2 ;;
    --rx-priority) RX_PRIORITY="${2:?}"; shift 2 ;;
    --spin-us) SPIN_US="${2:?}"; shift 2 ;;
    --no-zero) SKIP_ZERO=1; shift ;;
    --panda) PANDA=1; shift ;;
    --panda-config) PANDA_CONFIG="${2:?}"; PANDA=1; shift 2 ;;
    --spin) SPIN=1; shift ;;
    --cpus) CPUS="${2:?}"; shift 2 ;;
    --transports) TRANSPORTS="${2:?}"; shift 2 ;;
    -h | --help) usage; exit 0 ;;
    *) usage >&2; die "unknown option: $1" ;;
  esac
done

is_num() { [[ "$1" =~ ^[0-9]+([.][0-9]+)?$ ]]; }
{ is_num "$DURATION" && awk "BEGIN{exit !($DURATION >= 3)}"; } || die "--duration: a number >= 3 s"
for n in $PAIRS; do [[ "$n" =~ ^[1-9][0-9]*$ ]] || die "--pairs: positive integers, got '$n'"; done
[ -n "$PAIRS" ] || [ -n "$TRANSPORTS" ] || die "--pairs: empty"
for t in $TRANSPORTS; do
  [[ "$t" =~ ^(cyclonedds|fastdds):(cyclonedds|fastdds):(cyclonedds|fastdds)$ ]] ||
    die "--transports: entries leader:channel:follower of cyclonedds or fastdds, got '$t'"
done
for v in "$DOMAIN_BASE" "$DDSPERF_DOMAIN"; do [[ "$v" =~ ^[0-9]+$ ]] || die "domain: '$v'"; done
is_num "$DDSPERF_DURATION" || die "--ddsperf-duration: a number"
is_num "$FLOOR_DURATION" || die "--floor-duration: a number"
is_num "$WAIT_LOAD" || die "--wait-load: a number"
is_num "$MAX_WAIT" || die "--max-wait: a number"
[ -z "$RT_PRIORITY" ] || [[ "$RT_PRIORITY" =~ ^[0-9]+$ ]] || die "--rt-priority: 0..99"
n_runs=$(( $(wc -w <<<"$PAIRS") * (2 - SKIP_ZERO) + $(wc -w <<<"$TRANSPORTS") + PANDA ))
(( DOMAIN_BASE + n_runs - 1 <= 230 )) || die "--domain: runs need domains $DOMAIN_BASE..$((DOMAIN_BASE + n_runs - 1)), the programs take 0..230"
(( DDSPERF_DOMAIN + 1 <= 232 && DDSPERF_DOMAIN >= 1 )) || die "--ddsperf-domain: 1..231"
[ -x "$BIN/relay_probe" ] || die "$BIN/relay_probe not found (build with the benchmarks)"
[ -x "$BIN/sleep_floor" ] || die "$BIN/sleep_floor not found (build with the benchmarks)"
PIN=()
if [ -n "$CPUS" ]; then
  [[ "$CPUS" =~ ^[0-9]+([,-][0-9]+)*$ ]] || die "--cpus: a CPU list such as 0 or 0,1 or 0-1"
  command -v taskset >/dev/null || die "taskset not found (apt-get install util-linux)"
  taskset -c "$CPUS" true 2>/dev/null || die "--cpus $CPUS: not CPUs of this machine"
  PIN=(taskset -c "$CPUS")
fi
for p in teleop-leader teleop-follower teleop-channel; do
  [ -x "$BIN/$p" ] || die "$BIN/$p not found (build first, or --bin DIR)"
done
[ -f "$CONFIG" ] || die "no config $CONFIG"
[ "$PANDA" -eq 0 ] || [ -f "$PANDA_CONFIG" ] || die "no config $PANDA_CONFIG"
[ "$PANDA" -eq 0 ] || grep -qw 1 <<<"$PAIRS" || die "--panda runs beside paper-n1: --pairs must include 1"
command -v python3 >/dev/null || die "python3 not found (apt-get install python3)"
command -v ddsperf >/dev/null || die "ddsperf not found (apt-get install cyclonedds-tools)"

# DDS never leaves loopback here (docs/system.md, "DDS configuration").
export CYCLONEDDS_URI="file://$ROOT/config/dds/loopback.xml"
export TELEOP_FASTDDS_PROFILES="$ROOT/config/dds/fastdds-loopback.xml"
unset FASTRTPS_DEFAULT_PROFILES_FILE

[ -n "$OUT" ] || OUT="/tmp/teleop-runtime-bench-$(date +%Y%m%d-%H%M%S)"
mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"
COMMAND_LINE="bench/runtime_bench.sh --duration $DURATION --pairs \"$PAIRS\" --out $OUT"
[ "$SKIP_ZERO" -eq 0 ] || COMMAND_LINE+=" --no-zero"
[ "$PANDA" -eq 0 ] || COMMAND_LINE+=" --panda"
[ "$SPIN" -eq 0 ] || COMMAND_LINE+=" --spin"
[ -z "$CPUS" ] || COMMAND_LINE+=" --cpus $CPUS"
[ -z "$TRANSPORTS" ] || COMMAND_LINE+=" --transports \"$TRANSPORTS\""
[ -z "$RT_PRIORITY" ] || COMMAND_LINE+=" --rt-priority $RT_PRIORITY"
[ -z "$RX_PRIORITY" ] || [[ "$RX_PRIORITY" =~ ^[0-9]+$ ]] || die "--rx-priority: 0..99"
[ -z "$RX_PRIORITY" ] || COMMAND_LINE+=" --rx-priority $RX_PRIORITY"
[ -z "$SPIN_US" ] || [[ "$SPIN_US" =~ ^[0-9]+$ ]] || die "--spin-us: 0..900"
[ -z "$SPIN_US" ] || COMMAND_LINE+=" --spin-us $SPIN_US"

# --- processes we started: stopped on Ctrl-C, by their pid only ----------------------------
CHILDREN=()
SPINNERS=()
on_signal() {
  echo "runtime_bench: interrupted, stopping ${#CHILDREN[@]} process(es)" >&2
  for p in "${CHILDREN[@]}" "${SPINNERS[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  exit 130
}
trap on_signal INT TERM

# The helpers below fork nothing: at 10 pairs the machine is saturated and a sampler that
# forks (date, cat) falls seconds behind.
now_ns() { local t=${EPOCHREALTIME//[!0-9]/}; echo "${t}000"; }  # µs resolution
# shellcheck source=bench/load.sh
source "$(dirname "${BASH_SOURCE[0]}")/load.sh"
sleep_until_ns() {
  local d=$(( $1 - $(now_ns) ))
  (( d > 0 )) && sleep "$(printf '%d.%09d' $((d / 1000000000)) $((d % 1000000000)))"
  return 0
}
# TICKS = utime + stime of a process in clock ticks (fields 14 and 15 of /proc/PID/stat;
# the comm field may hold spaces, so split after its closing parenthesis), or "" once it
# is gone.
proc_ticks() {
  local s f
  TICKS=""
  read -r s 2>/dev/null <"/proc/$1/stat" || return 0
  s=${s##*) }
  read -r -a f <<<"$s"
  TICKS=$(( f[11] + f[12] ))
}
# MACHINE = "busy steal total" of all CPUs (/proc/stat) in ticks.
machine_ticks() {
  local _c user nice system idle iowait irq softirq steal _rest
  read -r _c user nice system idle iowait irq softirq steal _rest </proc/stat
  MACHINE="$((user + nice + system + irq + softirq + steal)) $steal $((user + nice + system + idle + iowait + irq + softirq + steal))"
}

# Busy loops at the lowest CFS weight, one per CPU: they keep the vCPUs out of idle (whose
# exit to the hypervisor costs wake-up latency); every other thread preempts them.
start_spinners() {
  local c
  for ((c = 0; c < $(nproc); c++)); do
    nice -n 19 yes >/dev/null &
    SPINNERS+=($!)
  done
}
stop_spinners() {
  local p
  for p in "${SPINNERS[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${SPINNERS[@]}"; do wait "$p" 2>/dev/null || true; done
  SPINNERS=()
}

# --- wait for a quiet machine -------------------------------------------------------------
LOAD_BEFORE="$(loadavg)"
wait_for_load "$WAIT_LOAD" "$MAX_WAIT" 10
LOAD_START="$(loadavg)"
echo "== runtime bench: $(basename "$CONFIG"), ${DURATION} s per run, pairs: $PAIRS, out: $OUT"
echo "== load average at start: $LOAD_START (before waiting: $LOAD_BEFORE)"

# --- one run: N pairs through one channel ---------------------------------------------------
# run_set KIND N DOMAIN [--set K=V]...   (RUN_CONFIG: the scenario, default --config)
run_set() {
  local kind="$1" n="$2" domain="$3"
  shift 3
  local dir="$OUT/runs/$kind-n$n"
  rm -rf "$dir"
  mkdir -p "$dir/logs"
  # Discovery of 2N+1 participants on loopback takes well under a second; the margin is
  # generous so that every endpoint starts at tick 0 (first_tick is checked afterwards).
  local start_at=$(( $(now_ns) + (3000 + 300 * n) * 1000000 ))
  local common=(--config "${RUN_CONFIG:-$CONFIG}" "$@" --domain "$domain" --start-at "$start_at"
                --duration "$DURATION" --quiet)
  [ -z "$RT_PRIORITY" ] || common+=(--rt-priority "$RT_PRIORITY")
  [ -z "$RX_PRIORITY" ] || common+=(--rx-priority "$RX_PRIORITY")
  [ -z "$SPIN_US" ] || common+=(--spin-us "$SPIN_US")
  local pairs_args=() i
  for ((i = 0; i < n; i++)); do pairs_args+=(--pair "$i"); done
  local load
  load="$(loadavg)"
  echo "-- $kind, $n pair(s), domain $domain, load $load"

  local pids=() names=()
  mkdir -p "$dir/channel"
  "${PIN[@]}" "$BIN/teleop-channel" "${common[@]}" "${pairs_args[@]}" --out "$dir/channel" \
    --transport "$TR_CHANNEL" \
    2>"$dir/logs/channel.log" &
  pids+=($!); names+=(channel)
  for ((i = 0; i < n; i++)); do
    mkdir -p "$dir/leader-$i" "$dir/follower-$i"
    "${PIN[@]}" "$BIN/teleop-leader" "${common[@]}" --pair "$i" --out "$dir/leader-$i" \
      --transport "$TR_LEADER" \
      2>"$dir/logs/leader-$i.log" &
    pids+=($!); names+=("leader-$i")
    "${PIN[@]}" "$BIN/teleop-follower" "${common[@]}" --pair "$i" --out "$dir/follower-$i" \
      --transport "$TR_FOLLOWER" \
      2>"$dir/logs/follower-$i.log" &
    pids+=($!); names+=("follower-$i")
  done
  CHILDREN=("${pids[@]}")

  # CPU over the steady part of the run, [start + 1 s, start + duration - 0.5 s], sampled
  # once a second: a process's window ends at its last sample (should the sampler be late).
  local dur_ns
  dur_ns=$(awk "BEGIN{printf \"%.0f\", $DURATION * 1e9}")  # not %d: 32-bit in mawk
  local a_ns=$(( start_at + 1000000000 )) b_ns=$(( start_at + dur_ns - 500000000 ))
  local ta=() tb=() wa=() wb=() ma mb wma wmb k t next
  sleep_until_ns "$a_ns"
  t=$(now_ns); machine_ticks; ma=$MACHINE; wma=$t
  for k in "${!pids[@]}"; do proc_ticks "${pids[$k]}"; ta[k]=$TICKS; wa[k]=$t; tb[k]=""; wb[k]=""; done
  next=$a_ns
  while :; do
    next=$(( next + 1000000000 ))
    (( next < b_ns )) || next=$b_ns
    sleep_until_ns "$next"
    t=$(now_ns); machine_ticks; mb=$MACHINE; wmb=$t
    for k in "${!pids[@]}"; do
      proc_ticks "${pids[$k]}"
      [ -z "$TICKS" ] || { tb[k]=$TICKS; wb[k]=$t; }
    done
    (( next < b_ns )) || break
  done

  local rcs=() rc failed=0
  for k in "${!pids[@]}"; do
    rc=0
    wait "${pids[$k]}" || rc=$?
    rcs+=("$rc")
    if [ "$rc" -ne 0 ]; then
      failed=1
      echo "   ${names[$k]} exited with $rc: $(tail -n 3 "$dir/logs/${names[$k]}.log" | tr '\n' ' ')" >&2
    fi
  done
  CHILDREN=()

  {
    printf '{"kind": "%s", "pairs": %d, "domain": %d, "start_at_ns": %s, "load_before": "%s",\n' \
      "$kind" "$n" "$domain" "$start_at" "$load"
    printf ' "load_after": "%s", "clk_tck": %d, "window_ns": [%s, %s],\n' "$(loadavg)" \
      "$(getconf CLK_TCK)" "$wma" "$wmb"
    printf ' "machine_ticks": {"a": [%s], "b": [%s]}, "processes": [\n' "${ma// /, }" "${mb// /, }"
    for k in "${!pids[@]}"; do
      [ "$k" -eq 0 ] || printf ',\n'
      printf '  {"name": "%s", "pid": %d, "exit": %d, "ticks_a": %s, "ticks_b": %s, "t_a_ns": %s, "t_b_ns": %s}' \
        "${names[$k]}" "${pids[$k]}" "${rcs[$k]}" "${ta[$k]:-null}" "${tb[$k]:-null}" \
        "${wa[$k]:-null}" "${wb[$k]:-null}"
    done
    printf '\n]}\n'
  } >"$dir/meta.json"
  return "$failed"
}

FAILED=0
# ddsperf and the floor first, on the quiet machine: the 10-pair runs leave a high load.
[ "$SPIN" -eq 0 ] || start_spinners

# --- ddsperf: the DDS round trip on loopback, same CYCLONEDDS_URI ------------------------
# run_ddsperf NAME DOMAIN PING-ARGS...
run_ddsperf() {
  local name="$1" domain="$2"
  shift 2
  mkdir -p "$OUT/ddsperf"
  echo "-- ddsperf $name: ping $* (domain $domain, ${DDSPERF_DURATION} s), load $(loadavg)"
  "${PIN[@]}" ddsperf -i "$domain" pong >"$OUT/ddsperf/$name-pong.txt" 2>&1 &
  local pong=$!
  CHILDREN=("$pong")
  sleep 0.5
  local rc=0
  "${PIN[@]}" ddsperf -Qinitwait:10 -Qminmatch:1 -D "$DDSPERF_DURATION" -i "$domain" ping "$@" \
    >"$OUT/ddsperf/$name-ping.txt" 2>&1 || rc=$?
  kill -INT "$pong" 2>/dev/null || true
  wait "$pong" 2>/dev/null || true
  CHILDREN=()
  [ "$rc" -eq 0 ] || { echo "   ddsperf ping exited with $rc" >&2; FAILED=1; }
}
# The reference: a ping at the control rate with the payload size of a serialized 2-joint
# StateSample (idl/teleop.idl: 136 bytes of CDR), as the runtime's traffic; and the classic
# back-to-back ping, which keeps both CPUs busy and so gives the lowest round trip.
run_ddsperf rate1k "$DDSPERF_DOMAIN" 1kHz size 136
run_ddsperf b2b $((DDSPERF_DOMAIN + 1))

# --- the bare relay: the runtime's two hops without the programs ---------------------------
# relay_probe at 1 kHz, with the programs' real-time settings (SCHED_FIFO source loop and
# Cyclone's receive threads as the programs have them).
run_relay_probe() {
  local domain=$((DDSPERF_DOMAIN - 1)) prio="${RT_PRIORITY:-80}" rc=0
  local rx=()
  [ -z "$RX_PRIORITY" ] || rx=(--rx-priority "$RX_PRIORITY")
  local samples n
  samples=$(awk "BEGIN{printf \"%d\", $DDSPERF_DURATION * 1000}")
  (( samples >= 1000 )) || samples=1000
  mkdir -p "$OUT/relay"
  echo "-- relay probe: source -> relay -> sink, 1 kHz, $samples samples (domain $domain), load $(loadavg)"
  "${PIN[@]}" "$BIN/relay_probe" relay --domain "$domain" --rt-priority "$prio" "${rx[@]}" \
    --timeout $(( samples / 1000 + 60 )) 2>"$OUT/relay/relay.log" &
  local relay=$!
  "${PIN[@]}" "$BIN/relay_probe" sink --domain "$domain" --rt-priority "$prio" "${rx[@]}" \
    --samples "$samples" --timeout $(( samples / 1000 + 40 )) >"$OUT/relay/sink.json" 2>"$OUT/relay/sink.log" &
  local sink=$!
  CHILDREN=("$relay" "$sink")
  sleep 0.5
  "${PIN[@]}" "$BIN/relay_probe" source --domain "$domain" --rt-priority "$prio" "${rx[@]}" \
    --samples "$samples" 2>"$OUT/relay/source.log" || rc=$?
  wait "$sink" || rc=$?
  kill -TERM "$relay" 2>/dev/null || true
  wait "$relay" 2>/dev/null || true
  CHILDREN=()
  [ "$rc" -eq 0 ] || { echo "   relay probe failed ($rc): $(cat "$OUT/relay/"*.log | tail -n 3 | tr '\n' ' ')" >&2; FAILED=1; }
}
run_relay_probe
stop_spinners

# --- the platform's floor: a bare absolute clock_nanosleep loop at 1 kHz -----------------
if awk "BEGIN{exit !($FLOOR_DURATION > 0)}"; then
  mkdir -p "$OUT/floor"
  prio="${RT_PRIORITY:-80}"
  echo "-- bare clock_nanosleep loop (bench/sleep_floor.cpp), ${FLOOR_DURATION} s, SCHED_FIFO $prio, load $(loadavg)"
  "$BIN/sleep_floor" "$FLOOR_DURATION" "$prio" >"$OUT/floor/floor.json" || rm -f "$OUT/floor/floor.json"
  echo "-- the same with $(nproc) nice-19 busy loops (no idle vCPU)"
  start_spinners
  "$BIN/sleep_floor" "$FLOOR_DURATION" "$prio" >"$OUT/floor/floor-spin.json" ||
    rm -f "$OUT/floor/floor-spin.json"
  stop_spinners
fi
ZERO='{"type":"constant","value":0}'
[ "$SPIN" -eq 0 ] || { echo "== --spin: $(nproc) nice-19 busy loops run during the runs"; start_spinners; }
idx=0
for n in $PAIRS; do
  run_set paper "$n" $((DOMAIN_BASE + idx)) || FAILED=1
  idx=$((idx + 1))
  if [ "$PANDA" -eq 1 ] && [ "$n" -eq 1 ]; then
    RUN_CONFIG="$PANDA_CONFIG" run_set panda 1 $((DOMAIN_BASE + idx)) || FAILED=1
    idx=$((idx + 1))
  fi
  if [ "$SKIP_ZERO" -eq 0 ]; then
    run_set zero "$n" $((DOMAIN_BASE + idx)) --set "delay.forward=$ZERO" --set "delay.backward=$ZERO" ||
      FAILED=1
    idx=$((idx + 1))
  fi
done
# One pair, zero delay, per transport mix (docs/transport.md): runs/xport-<l>-<c>-<f>-n1.
for t in $TRANSPORTS; do
  IFS=: read -r TR_LEADER TR_CHANNEL TR_FOLLOWER <<<"$t"
  run_set "xport-$TR_LEADER-$TR_CHANNEL-$TR_FOLLOWER" 1 $((DOMAIN_BASE + idx)) \
    --set "delay.forward=$ZERO" --set "delay.backward=$ZERO" || FAILED=1
  idx=$((idx + 1))
done
TR_LEADER=cyclonedds TR_CHANNEL=cyclonedds TR_FOLLOWER=cyclonedds
stop_spinners
LOAD_END="$(loadavg)"

# --- the figures ----------------------------------------------------------------------------
export RB_OUT="$OUT" RB_PAIRS="$PAIRS" RB_DURATION="$DURATION" RB_CONFIG="$CONFIG" \
  RB_COMMAND="$COMMAND_LINE" RB_LOAD_BEFORE="$LOAD_BEFORE" RB_LOAD_START="$LOAD_START" \
  RB_LOAD_END="$LOAD_END" RB_SKIP_ZERO="$SKIP_ZERO" RB_DDSPERF_DURATION="$DDSPERF_DURATION" \
  RB_SPIN="$SPIN" RB_CPUS="$CPUS" RB_TRANSPORTS="$TRANSPORTS" RB_PANDA="$PANDA" \
  RB_PANDA_CONFIG="$PANDA_CONFIG"
python3 "$ROOT/bench/runtime_bench_report.py"

if [ "$FAILED" -ne 0 ]; then
  echo "runtime_bench: some process failed (see $OUT/runs/*/logs)" >&2
  exit 1
fi
