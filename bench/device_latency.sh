#!/usr/bin/env bash
# bench/device_latency.sh: what the device boundary costs (issue 24, "Timing"). A benchmark,
# not a test: it prints the figures, writes OUT/results.json and OUT/results.md, and exits 0
# whenever every run completed.
#
# REPS times, alternating, on the paper scenario with controller.B=1 (the paper's gains are
# unstable behind the one-tick boundary: docs/control.md, "Gains behind the device
# boundary"), one `teleop run` with the devices inside the endpoints (internal) and one with
# both behind the boundary (`--device both`: five processes). Then ddsperf ping/pong at 1 kHz
# with a payload of about a 2-joint JointState's CDR, the DDS round trip the command latency
# (measured state published -> command received, the devices' `commands.latency_us`) is
# compared with. The endpoints' wake-up lateness (period_jitter_us) of both kinds of run side
# by side, as ratios (docs/results.md, "Machine"). Figures by bench/device_latency_report.py.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=bench/load.sh
source "$ROOT/bench/load.sh"

DURATION=20
REPS=2
OUT=""
BIN="${TELEOP_BUILD:-$ROOT/build}/bin"
CONFIG="$ROOT/config/paper.json"
DOMAIN_BASE=120
DDSPERF_DURATION=20
DDSPERF_SIZE=112
WAIT_LOAD=1.0
MAX_WAIT=300

usage() {
  cat <<USAGE
Usage: bench/device_latency.sh [OPTIONS]

The device boundary's command latency (state published -> command received) p50/p99 beside
the ddsperf round trip, and the endpoints' loop jitter with and without the boundary.

Options:
  --duration S      run time of each teleop run in s (default $DURATION)
  --reps N          runs of each kind, alternating (default $REPS)
  --out DIR         where the runs and the results go (default: a new folder under /tmp)
  --domain N        first DDS domain; run i uses N+i, ddsperf N+2·REPS (default $DOMAIN_BASE)
  --ddsperf-duration S  length of the ddsperf ping run (default $DDSPERF_DURATION)
  --wait-load L     wait (at most $MAX_WAIT s) for a 1-minute load average below L before
                    measuring (default $WAIT_LOAD; 0: do not wait)
  -h, --help        this text
USAGE
}

die() { echo "device_latency: $*" >&2; exit 2; }
is_num() { [[ "$1" =~ ^[0-9]+([.][0-9]+)?$ ]]; }

while [ $# -gt 0 ]; do
  case "$1" in
    --duration) DURATION="${2:?--duration S}"; shift 2 ;;
    --reps) REPS="${2:?--reps N}"; shift 2 ;;
    --out) OUT="${2:?--out DIR}"; shift 2 ;;
    --domain) DOMAIN_BASE="${2:?--domain N}"; shift 2 ;;
    --ddsperf-duration) DDSPERF_DURATION="${2:?--ddsperf-duration S}"; shift 2 ;;
    --wait-load) WAIT_LOAD="${2:?--wait-load L}"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) usage >&2; die "unknown option: $1" ;;
  esac
done
is_num "$DURATION" || die "--duration: expected a number of seconds, got $DURATION"
[[ "$REPS" =~ ^[1-9][0-9]?$ ]] || die "--reps: expected 1..99, got $REPS"
[[ "$DOMAIN_BASE" =~ ^[0-9]+$ ]] && (( DOMAIN_BASE >= 1 && DOMAIN_BASE + 2 * REPS <= 232 )) ||
  die "--domain: expected 1..$((232 - 2 * REPS)), got $DOMAIN_BASE"
is_num "$DDSPERF_DURATION" || die "--ddsperf-duration: expected a number of seconds"
is_num "$WAIT_LOAD" || die "--wait-load: expected a number"
[ -x "$BIN/teleop" ] && [ -x "$BIN/teleop-device" ] || die "no built programs in $BIN (scripts/test builds them)"
command -v ddsperf >/dev/null || die "ddsperf not found (apt-get install cyclonedds-tools)"
[ -n "$OUT" ] || OUT="$(mktemp -d /tmp/device-latency.XXXXXX)"
mkdir -p "$OUT" || die "--out $OUT: cannot create it"
[ -d "$OUT" ] && [ -w "$OUT" ] || die "--out $OUT: not a writable directory"
export CYCLONEDDS_URI="${CYCLONEDDS_URI:-file://$ROOT/config/dds/loopback.xml}"

CHILDREN=()
cleanup() { for p in "${CHILDREN[@]}"; do kill -INT "$p" 2>/dev/null || true; done; }
trap cleanup EXIT
trap 'echo "device_latency: interrupted; what ran is in $OUT" >&2; exit 130' INT TERM

wait_for_load "$WAIT_LOAD" "$MAX_WAIT" 10

# run NAME DOMAIN [teleop run options...]: one run of the paper scenario, B = 1.
run() {
  local name="$1" domain="$2" rc=0
  shift 2
  echo "-- $name: teleop run --duration $DURATION $* (domain $domain), load $(loadavg)"
  echo "$(loadavg)" >"$OUT/$name.load"
  "$BIN/teleop" run "$CONFIG" --set controller.B=1 --duration "$DURATION" --domain "$domain" \
    --quiet --out "$OUT/$name" "$@" >"$OUT/$name.log" 2>&1 || rc=$?
  [ "$rc" = 0 ] || echo "device_latency: $name exited $rc (see $OUT/$name.log)" >&2
  return "$rc"
}

FAILED=0
for ((i = 0; i < REPS; i++)); do
  run "internal-$i" $((DOMAIN_BASE + 2 * i)) || FAILED=1
  run "boundary-$i" $((DOMAIN_BASE + 2 * i + 1)) --device both || FAILED=1
done

echo "-- ddsperf: ping 1kHz size $DDSPERF_SIZE (${DDSPERF_DURATION} s), load $(loadavg)"
mkdir -p "$OUT/ddsperf"
domain=$((DOMAIN_BASE + 2 * REPS))
ddsperf -i "$domain" pong >"$OUT/ddsperf/rate1k-pong.txt" 2>&1 &
CHILDREN=($!)
sleep 0.5
ddsperf -Qinitwait:10 -Qminmatch:1 -D "$DDSPERF_DURATION" -i "$domain" ping 1kHz size \
  "$DDSPERF_SIZE" >"$OUT/ddsperf/rate1k-ping.txt" 2>&1 || FAILED=1
cleanup
wait 2>/dev/null || true
CHILDREN=()

python3 "$ROOT/bench/device_latency_report.py" "$OUT" "$REPS"
echo "device_latency: results in $OUT/results.md"
exit "$FAILED"
