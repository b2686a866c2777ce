#!/usr/bin/env bash
# Three "hosts" on one machine: teleop-leader, teleop-channel and teleop-follower, each in a
# network namespace of its own, joined by veth pairs to a Linux bridge in a fourth
# ("switch") namespace, talking Cyclone DDS over those veths (issue 4, item 3;
# docs/deploy.md, "Three hosts on one machine (network namespaces)").
#
#   namespace                    interface      address          program
#   teleop-netns-PID-leader      veth-leader    SUBNET.1/24      teleop-leader
#   teleop-netns-PID-channel     veth-channel   SUBNET.2/24      teleop-channel
#   teleop-netns-PID-follower    veth-follower  SUBNET.3/24      teleop-follower
#   teleop-netns-PID-switch      teleop-br (bridge) with ports sw-leader, sw-channel, sw-follower
#
# The veths are created directly inside the namespaces, so the root namespace gets no
# interface, address or route, and the host namespaces have no route out: DDS traffic
# cannot leave the four namespaces. Every program gets a Cyclone DDS configuration bound to
# its namespace's veth by name, multicast off, unicast peers = the three addresses.
#
# Runs the scenario twice, with runtime.clock_sync "synchronized" and "none", and checks the
# programs' logs. With --secure the three run with DDS Security (docs/security.md): a PKI made
# by `teleop pki init`, each host given only its own identity by `teleop pki export`, and
# everything else (the PKI with the CA keys, the other hosts' keys) hidden from its program
# by an empty tmpfs mounted over it in the program's own mount namespace. Everything it created is removed on exit, also on failure or Ctrl-C.
#
# Exit codes: 0 all checks passed, 1 a check failed, 2 bad command line / missing program,
# 77 cannot run here (not root, no `ip netns`, cannot create a namespace, veth or bridge).
set -u -o pipefail

REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)

usage() {
  cat <<EOF
Usage: deploy/netns/run.sh [options]

Runs teleop-leader, teleop-channel and teleop-follower as three hosts on one machine
(network namespaces joined by a bridge) and checks their logs. Needs root and \`ip netns\`.

Options:
  --bin-dir DIR      where teleop-leader/-channel/-follower and teleop are (default: build/bin)
  --config FILE      scenario (default: config/paper.json)
  --out DIR          output directory, kept (default: a mktemp dir, removed after a pass
                     unless --keep, kept after a failure)
  --keep             keep the default output directory after a pass too
  --domain N         DDS domain id (default: 64)
  --duration S       run length per case (default: 4)
  --delay S          constant one-way delay, both directions (default: 0.05)
  --subnet A.B.C     /24 of the three hosts: .1 leader, .2 channel, .3 follower
                     (default: 10.213.0)
  --tol S            allowed |measured delay p50 - delay| (default: 0.005)
  --track-tol F      allowed relative deviation of the rms tracking errors from
                     \`teleop sim\` of the same scenario (default: 0.03)
  --cases LIST       comma-separated subset of sync,none (default: sync,none)
  --lead S           --start-at this many seconds after launch (default: 3, and 6 when a
                     host is on Fast DDS: its secure discovery across the namespaces took
                     3.02 s once, docs/results.md)
  --secure           DDS Security: each host holds only its own key (docs/security.md)
  --transport L:C:F  the DDS implementation of leader:channel:follower, each cyclonedds or
                     fastdds (default cyclonedds:cyclonedds:cyclonedds; docs/transport.md);
                     a Fast DDS host gets a copy of config/dds/fastdds-lan.xml
  -h, --help         this text

Exit codes: 0 pass, 1 a check failed, 2 usage error, 77 cannot run here (reason printed).
EOF
}

# ---- command line ----------------------------------------------------------------------
BIN_DIR="$REPO/build/bin"
CONFIG="$REPO/config/paper.json"
OUT=""
KEEP=0
DOMAIN=64
DURATION=4
DELAY=0.05
SUBNET=10.213.0
TOL=0.005
TRACK_TOL=0.03
CASES="sync,none"
LEAD=
MATCH_TIMEOUT=15
SECURE=0
TRANSPORT=cyclonedds:cyclonedds:cyclonedds

die_usage() { echo "run.sh: $*" >&2; echo "run.sh: see --help" >&2; exit 2; }
need_arg() { [ $# -ge 2 ] || die_usage "$1 needs a value"; }
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --bin-dir) need_arg "$@"; BIN_DIR=$2; shift 2 ;;
    --config) need_arg "$@"; CONFIG=$2; shift 2 ;;
    --out) need_arg "$@"; OUT=$2; shift 2 ;;
    --keep) KEEP=1; shift ;;
    --domain) need_arg "$@"; DOMAIN=$2; shift 2 ;;
    --duration) need_arg "$@"; DURATION=$2; shift 2 ;;
    --delay) need_arg "$@"; DELAY=$2; shift 2 ;;
    --subnet) need_arg "$@"; SUBNET=$2; shift 2 ;;
    --tol) need_arg "$@"; TOL=$2; shift 2 ;;
    --track-tol) need_arg "$@"; TRACK_TOL=$2; shift 2 ;;
    --cases) need_arg "$@"; CASES=$2; shift 2 ;;
    --lead) need_arg "$@"; LEAD=$2; shift 2 ;;
    --secure) SECURE=1; shift ;;
    --transport) need_arg "$@"; TRANSPORT=$2; shift 2 ;;
    *) die_usage "unknown argument '$1'" ;;
  esac
done

is_num() { [[ $1 =~ ^[0-9]+([.][0-9]+)?$ ]]; }
[[ $TRANSPORT =~ ^(cyclonedds|fastdds):(cyclonedds|fastdds):(cyclonedds|fastdds)$ ]] ||
  die_usage "--transport must be leader:channel:follower of cyclonedds or fastdds, got '$TRANSPORT'"
declare -A TRANSPORT_OF=()
IFS=: read -r TRANSPORT_OF[leader] TRANSPORT_OF[channel] TRANSPORT_OF[follower] <<<"$TRANSPORT"
# DDS Security across vendors fails whenever Fast DDS 2.9 starts the handshake (docs/security.md,
# "Interoperability"): one vendor for the three, as `teleop run` requires.
[[ $SECURE -eq 0 || ${TRANSPORT_OF[leader]} == "${TRANSPORT_OF[channel]}" && ${TRANSPORT_OF[channel]} == "${TRANSPORT_OF[follower]}" ]] ||
  die_usage "--secure: DDS Security needs the three programs on one vendor (--transport $TRANSPORT; docs/security.md, \"Interoperability\")"
[[ $DOMAIN =~ ^[0-9]+$ ]] && [ "$DOMAIN" -le 230 ] || die_usage "--domain must be 0..230"
# Fast DDS is slower to discover (docs/transport.md), with DDS Security the more so: an
# all-Fast DDS secure run matched 3.023 s after launch, 23 ms late for a 3 s lead.
if [ -z "$LEAD" ]; then LEAD=3; [[ $TRANSPORT == *fastdds* ]] && LEAD=6; fi
for v in DURATION DELAY TOL TRACK_TOL LEAD; do is_num "${!v}" || die_usage "bad number for $v: ${!v}"; done
[[ $SUBNET =~ ^[0-9]{1,3}\.[0-9]{1,3}\.[0-9]{1,3}$ ]] || die_usage "--subnet must look like 10.213.0"
IFS=, read -r -a CASE_LIST <<<"$CASES"
for c in "${CASE_LIST[@]}"; do
  [ "$c" = sync ] || [ "$c" = none ] || die_usage "--cases: unknown case '$c' (sync, none)"
done
[ -f "$CONFIG" ] || die_usage "no scenario file $CONFIG"
CONFIG=$(cd "$(dirname "$CONFIG")" && pwd)/$(basename "$CONFIG")
for p in teleop-leader teleop-channel teleop-follower teleop; do
  [ -x "$BIN_DIR/$p" ] || die_usage "no program $BIN_DIR/$p (build first, or give --bin-dir)"
done
BIN_DIR=$(cd "$BIN_DIR" && pwd)

skip() { echo "SKIP: $*"; exit 77; }

# ---- can this machine run it? ----------------------------------------------------------
[ "$(id -u)" -eq 0 ] || skip "needs root (network namespaces, veth and bridge devices); run as root or with sudo"
command -v ip >/dev/null 2>&1 || skip "no 'ip' command (package iproute2)"
ip netns list >/dev/null 2>&1 || skip "'ip netns' does not work here: $(ip netns list 2>&1 | head -1)"

# ---- names, addresses ------------------------------------------------------------------
ROLES=(leader channel follower)
declare -A ADDR=([leader]=$SUBNET.1 [channel]=$SUBNET.2 [follower]=$SUBNET.3)
PREFIX="teleop-netns-$$"
NS_SW="$PREFIX-switch"
declare -A NS=([leader]="$PREFIX-leader" [channel]="$PREFIX-channel" [follower]="$PREFIX-follower")
BRIDGE=teleop-br
CREATED_NS=()   # namespaces this run created, in creation order
PIDS=()         # programs this run started (pids of `ip netns exec`, which execs the program)
FAILS=0
DEFAULT_OUT=0

if [ -z "$OUT" ]; then
  OUT=$(mktemp -d "${TMPDIR:-/tmp}/teleop-netns.XXXXXX") || { echo "run.sh: mktemp failed" >&2; exit 2; }
  DEFAULT_OUT=1
fi
mkdir -p "$OUT" || die_usage "cannot create $OUT"
OUT=$(cd "$OUT" && pwd)

# ---- teardown --------------------------------------------------------------------------
stop_programs() {
  local pid alive i
  for pid in "${PIDS[@]}"; do kill -TERM "$pid" 2>/dev/null; done
  for i in $(seq 50); do
    alive=0
    for pid in "${PIDS[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ $alive -eq 0 ] && break
    sleep 0.1
  done
  for pid in "${PIDS[@]}"; do kill -KILL "$pid" 2>/dev/null; done
  for pid in "${PIDS[@]}"; do wait "$pid" 2>/dev/null; done
  PIDS=()
}

# Removes one namespace of ours: kills what still runs in it (only programs this script
# started can be there), deletes its links (a veth's peer goes with it), then the namespace.
remove_ns() {
  local ns=$1 p link
  for p in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$p" 2>/dev/null; done
  for link in $(ip -n "$ns" -o link show 2>/dev/null | awk -F': ' '{sub(/@.*/, "", $2); print $2}'); do
    [ "$link" = lo ] || ip -n "$ns" link del "$link" 2>/dev/null
  done
  ip netns del "$ns" 2>/dev/null
}

cleanup() {
  local rc=$? ns left
  trap - EXIT INT TERM
  stop_programs
  for ((i = ${#CREATED_NS[@]} - 1; i >= 0; i--)); do remove_ns "${CREATED_NS[i]}"; done
  left=$(ip netns list 2>/dev/null | awk '{print $1}' | grep -F -- "$PREFIX-" || true)
  if [ -n "$left" ]; then
    echo "run.sh: could not remove namespace(s): $left" >&2
    [ "$rc" -eq 0 ] && rc=1
  elif [ ${#CREATED_NS[@]} -gt 0 ]; then
    echo "teardown: namespaces, veths and bridge of this run removed"
  fi
  if [ -n "${ROOT_LINKS:-}" ] && [ "$(root_links)" != "$ROOT_LINKS" ]; then
    echo "note: the root namespace's interfaces differ from before the run: $(root_links)" >&2
  fi
  if [ "$rc" -eq 0 ] && [ "$DEFAULT_OUT" -eq 1 ] && [ "$KEEP" -eq 0 ]; then
    rm -rf -- "$OUT"
  elif [ "$rc" -ne 77 ] || [ "$DEFAULT_OUT" -eq 0 ]; then
    echo "logs and results: $OUT"
  else
    rm -rf -- "$OUT"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'echo "run.sh: interrupted" >&2; exit 130' INT
trap 'echo "run.sh: terminated" >&2; exit 143' TERM

# A run killed with SIGKILL (e.g. by a ctest timeout) cannot clean up: remove namespaces of
# this script whose run is gone.
for ns in $(ip netns list 2>/dev/null | awk '{print $1}'); do
  if [[ $ns =~ ^teleop-netns-([0-9]+)-(leader|channel|follower|switch)$ ]]; then
    if ! kill -0 "${BASH_REMATCH[1]}" 2>/dev/null; then
      echo "removing stale namespace $ns (left by an earlier run that was killed)"
      remove_ns "$ns"
    fi
  fi
done

# The three hosts' namespaces are isolated, so an overlap with the root namespace's
# addresses would not conflict; say so anyway, it confuses readers of the logs.
if ip -4 -o addr show 2>/dev/null | awk '{print $4}' | grep -q "^$SUBNET\."; then
  echo "note: $SUBNET.0/24 is also used in the root namespace (no conflict: the hosts are isolated)"
fi

# ---- build the network -----------------------------------------------------------------
root_links() { ip -o link show 2>/dev/null | awk -F': ' '{sub(/@.*/, "", $2); print $2}' | sort | tr '\n' ' '; }
ROOT_LINKS=$(root_links)
setup_fail() { echo "SKIP: cannot build the namespace network: $*"; exit 77; }
quiet() { local err; err=$("$@" 2>&1) || { echo "$* -> $err"; return 1; }; }

for ns in "$NS_SW" "${NS[leader]}" "${NS[channel]}" "${NS[follower]}"; do
  msg=$(quiet ip netns add "$ns") || setup_fail "$msg"
  CREATED_NS+=("$ns")
  msg=$(quiet ip -n "$ns" link set lo up) || setup_fail "$msg"
  # No IPv6 chatter (router solicitations, DAD): the hosts use IPv4 only.
  ip netns exec "$ns" sh -c 'echo 1 > /proc/sys/net/ipv6/conf/all/disable_ipv6; echo 1 > /proc/sys/net/ipv6/conf/default/disable_ipv6' 2>/dev/null
done
msg=$(quiet ip -n "$NS_SW" link add "$BRIDGE" type bridge) || setup_fail "$msg"
msg=$(quiet ip -n "$NS_SW" link set "$BRIDGE" up) || setup_fail "$msg"
for r in "${ROLES[@]}"; do
  # Created inside the host namespace, the peer directly inside the switch namespace.
  msg=$(quiet ip -n "${NS[$r]}" link add "veth-$r" type veth peer name "sw-$r" netns "$NS_SW") ||
    setup_fail "$msg"
  msg=$(quiet ip -n "$NS_SW" link set "sw-$r" master "$BRIDGE") || setup_fail "$msg"
  msg=$(quiet ip -n "$NS_SW" link set "sw-$r" up) || setup_fail "$msg"
  msg=$(quiet ip -n "${NS[$r]}" addr add "${ADDR[$r]}/24" dev "veth-$r") || setup_fail "$msg"
  msg=$(quiet ip -n "${NS[$r]}" link set "veth-$r" up) || setup_fail "$msg"
done
echo "network: bridge $BRIDGE in $NS_SW"
if [ "$(root_links)" != "$ROOT_LINKS" ]; then
  echo "  FAIL  the root namespace's interfaces changed while building the network: $(root_links)"
  FAILS=$((FAILS + 1))
fi
for r in "${ROLES[@]}"; do
  printf '  %-9s %-28s veth-%-9s %s/24\n' "$r" "${NS[$r]}" "$r" "${ADDR[$r]}"
done

# ---- DDS configuration per host: the LAN templates of docs/deploy.md, filled in ----------
# config/dds/lan.xml (Cyclone) and config/dds/fastdds-lan.xml (Fast DDS) as a machine of its
# own would use them: bound to the host's veth, unicast discovery to the three addresses.
fill_dds_template() {  # fill_dds_template ROLE TEMPLATE OUT
  "$REPO/scripts/dds-profile" "$2" "$3" "IFACE=veth-$1" "OWN_IP=${ADDR[$1]}" \
    "LEADER_IP=${ADDR[leader]}" "CHANNEL_IP=${ADDR[channel]}" "FOLLOWER_IP=${ADDR[follower]}" ||
    setup_fail "cannot fill $2 for $1"
}
mkdir -p "$OUT/dds"
for r in "${ROLES[@]}"; do
  fill_dds_template "$r" "$REPO/config/dds/lan.xml" "$OUT/dds/$r.xml"
  fill_dds_template "$r" "$REPO/config/dds/fastdds-lan.xml" "$OUT/dds/$r-fastdds.xml"
done
echo "transports: leader ${TRANSPORT_OF[leader]}, channel ${TRANSPORT_OF[channel]}, follower ${TRANSPORT_OF[follower]}"

# ---- DDS Security: a PKI, one directory per host with only its own key ------------------
declare -A IDENTITY=([leader]=leader-0 [channel]=channel [follower]=follower-0)
declare -A HIDE=()      # per host: what its program must not see
declare -A SEC_ARGS=()  # per host: --security DIR
if [ "$SECURE" -eq 1 ]; then
  "$BIN_DIR/teleop" pki init "$OUT/pki" --days 1 >"$OUT/pki.log" 2>&1 ||
    { echo "run.sh: teleop pki init failed:"; cat "$OUT/pki.log"; exit 1; }
  for r in "${ROLES[@]}"; do
    "$BIN_DIR/teleop" pki export "$OUT/pki" "${IDENTITY[$r]}" "$OUT/keys/$r" >>"$OUT/pki.log" 2>&1 ||
      { echo "run.sh: teleop pki export failed:"; cat "$OUT/pki.log"; exit 1; }
    SEC_ARGS[$r]="--security $OUT/keys/$r"
  done
  for r in "${ROLES[@]}"; do
    HIDE[$r]="$OUT/pki"
    for o in "${ROLES[@]}"; do [ "$o" = "$r" ] || HIDE[$r]="${HIDE[$r]} $OUT/keys/$o"; done
  done
  echo "security: PKI in $OUT/pki; each host sees only $OUT/keys/<host>"
fi
# Runs "$@" in host $1's namespace with HIDE[$1] covered by empty tmpfs mounts (ip netns exec
# gives every command a mount namespace of its own, slave to the host's: nothing leaks out).
# It execs: call it in the background (its pid is then the program's) or in $( ).
in_host() {
  local r=$1; shift
  # shellcheck disable=SC2016
  exec ip netns exec "${NS[$r]}" env HIDE_DIRS="${HIDE[$r]:-}" sh -c \
    'for d in $HIDE_DIRS; do mount -t tmpfs -o size=4k,mode=0700 teleop-hidden "$d" || exit 97; done; exec "$@"' \
    sh "$@"
}

# ---- helpers: JSON values through scripts/json-get, float tests ---------------------------
jget() { python3 "$REPO/scripts/json-get" "$1" "$2" 2>/dev/null; }

# Float tests via awk: fcmp EXPR (e.g. "0.05 < 0.1") → status 0 if true.
fcmp() { awk "BEGIN { exit !($*) }"; }

check() {  # check DESCRIPTION CONDITION-COMMAND...
  local what=$1; shift
  if "$@"; then
    echo "  ok    $what"
  else
    echo "  FAIL  $what"
    FAILS=$((FAILS + 1))
  fi
}
eq() { [ "$1" = "$2" ]; }
near() { [ -n "$1" ] && fcmp "($1) - ($2) <= $3 && ($2) - ($1) <= $3"; }
ge() { [ -n "$1" ] && fcmp "($1) >= ($2)"; }
rel_near() { [ -n "$1" ] && [ -n "$2" ] && fcmp "($1) - ($2) <= $3 * ($2) && ($2) - ($1) <= $3 * ($2)"; }
nonempty() { [ -s "$1" ]; }
fmt() { if [ -n "$1" ]; then awk -v x="$1" 'BEGIN { printf "%.5f", x }'; else echo "?"; fi; }

counter() {  # counter ROLE IFACE tx|rx → packets
  ip netns exec "${NS[$1]}" cat "/sys/class/net/$2/statistics/${3}_packets" 2>/dev/null || echo 0
}

PERIOD=$(jget "$CONFIG" control_period)
is_num "${PERIOD:-x}" || PERIOD=0.001
TICKS=$(awk -v d="$DURATION" -v p="$PERIOD" 'BEGIN { printf "%d", d / p + 0.5 }')
MIN_SAMPLES=$(awk -v k="$TICKS" 'BEGIN { printf "%d", 0.8 * k }')
CONST="{\"type\":\"constant\",\"value\":$DELAY}"
DELAY_SETS=(--set "delay.forward=$CONST" --set "delay.backward=$CONST")

if [ "$SECURE" -eq 1 ]; then
  echo "security: what each host can read of the keys"
  for r in "${ROLES[@]}"; do
    keys=$(in_host "$r" find "$OUT" -name '*.key.pem' 2>&1 | sort | tr '\n' ' ')
    check "the $r host sees one private key, its own: ${keys:-none}" \
      eq "$keys" "$OUT/keys/$r/${IDENTITY[$r]}.key.pem "
  done
fi

# ---- reference: the batch simulator on the same scenario -------------------------------
echo "reference: teleop sim $(basename "$CONFIG") --duration $DURATION, constant $DELAY s both ways"
"$BIN_DIR/teleop" sim "$CONFIG" --duration "$DURATION" --quiet --out "$OUT/sim" \
  "${DELAY_SETS[@]}" >"$OUT/sim.log" 2>&1 || { echo "run.sh: teleop sim failed:"; cat "$OUT/sim.log"; exit 1; }
CONTROLLER=$(jget "$CONFIG" controller.type)
SIM_TRACK=$(jget "$OUT/sim/summary.json" "controllers.$CONTROLLER.rms_tracking_error")
SIM_DTRACK=$(jget "$OUT/sim/summary.json" "controllers.$CONTROLLER.rms_delayed_tracking_error")
echo "  $CONTROLLER: rms_tracking_error $SIM_TRACK, rms_delayed_tracking_error $SIM_DTRACK"

# ---- one case ---------------------------------------------------------------------------
SUMMARY_ROWS=()
run_case() {
  local name=$1 clock=$2 dir="$OUT/$1" r start_at deadline pid alive i rc
  local -A rcs tx0 tx1 lo0 lo1 sw0 sw1
  mkdir -p "$dir"
  for r in "${ROLES[@]}"; do
    tx0[$r]=$(counter "$r" "veth-$r" tx); lo0[$r]=$(counter "$r" lo tx)
    sw0[$r]=$(ip netns exec "$NS_SW" cat "/sys/class/net/sw-$r/statistics/tx_packets" 2>/dev/null || echo 0)
  done
  start_at=$(( $(date +%s%N) + $(awk -v l="$LEAD" 'BEGIN { printf "%.0f", l * 1e9 }') ))  # %.0f: mawk clamps %d to 2^31-1
  echo
  echo "case $name: runtime.clock_sync=$clock, --start-at $start_at, --duration $DURATION, domain $DOMAIN"
  PIDS=()
  local -A pid_of
  for r in channel leader follower; do
    # shellcheck disable=SC2086  # SEC_ARGS: two words or none
    in_host "$r" env -u FASTRTPS_DEFAULT_PROFILES_FILE CYCLONEDDS_URI="file://$OUT/dds/$r.xml" \
      TELEOP_FASTDDS_PROFILES="$OUT/dds/$r-fastdds.xml" \
      "$BIN_DIR/teleop-$r" --transport "${TRANSPORT_OF[$r]}" --config "$CONFIG" "${DELAY_SETS[@]}" --set "runtime.clock_sync=$clock" ${SEC_ARGS[$r]:-} \
      --domain "$DOMAIN" --pair 0 --start-at "$start_at" --duration "$DURATION" \
      --match-timeout "$MATCH_TIMEOUT" --out "$dir" --quiet >"$dir/$r.log" 2>&1 &
    pid_of[$r]=$!
    PIDS+=($!)
  done
  # Wait for the three, with a deadline well inside the ctest TIMEOUT.
  deadline=$(( $(date +%s) + ${LEAD%.*} + ${DURATION%.*} + MATCH_TIMEOUT + 30 ))
  while :; do
    alive=0
    for pid in "${PIDS[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ $alive -eq 0 ] && break
    if [ "$(date +%s)" -ge "$deadline" ]; then
      echo "  FAIL  the programs did not finish in time; stopping them"
      FAILS=$((FAILS + 1))
      for pid in "${PIDS[@]}"; do kill -TERM "$pid" 2>/dev/null; done
      sleep 2
      for pid in "${PIDS[@]}"; do kill -KILL "$pid" 2>/dev/null; done
      break
    fi
    sleep 0.2
  done
  for r in "${ROLES[@]}"; do
    wait "${pid_of[$r]}"; rcs[$r]=$?
  done
  PIDS=()
  for r in "${ROLES[@]}"; do
    tx1[$r]=$(counter "$r" "veth-$r" tx); lo1[$r]=$(counter "$r" lo tx)
    sw1[$r]=$(ip netns exec "$NS_SW" cat "/sys/class/net/sw-$r/statistics/tx_packets" 2>/dev/null || echo 0)
  done

  for r in "${ROLES[@]}"; do
    check "teleop-$r exited 0 (got ${rcs[$r]})" eq "${rcs[$r]}" 0
    [ "${rcs[$r]}" = 0 ] || sed 's/^/        | /' "$dir/$r.log" | tail -20
  done
  for f in leader.csv leader.json follower.csv follower.json channel.csv channel.json; do
    check "$f written" nonempty "$dir/$f"
  done
  for r in "${ROLES[@]}"; do
    v=$(jget "$dir/$r.json" transport)
    check "$r.json transport = ${TRANSPORT_OF[$r]} (got ${v:-?})" eq "$v" "${TRANSPORT_OF[$r]}"
  done

  local j v p50 cnt key
  key=one_way; [ "$clock" = none ] && key=round_trip_half
  for r in leader follower; do
    j="$dir/$r.json"
    check "$r.json clock_sync = $clock" eq "$(jget "$j" clock_sync)" "$clock"
    v=$(jget "$j" safe_hold_entries); check "$r.json safe_hold_entries = 0 (got ${v:-?})" eq "$v" 0
    v=$(jget "$j" mode_at_end); check "$r.json mode_at_end = engaged (got ${v:-?})" eq "$v" engaged
    v=$(jget "$j" interrupted); check "$r.json interrupted = false" eq "$v" false
    v=$(jget "$j" diverged); check "$r.json diverged = false" eq "$v" false
    v=$(jget "$j" first_tick); check "$r.json first_tick = 0 (started on time, got ${v:-?})" eq "$v" 0
    p50=$(jget "$j" "measured_delay_s.$key.p50"); cnt=$(jget "$j" "measured_delay_s.$key.count")
    check "$r.json measured_delay_s.$key.p50 = $(fmt "$p50") s, within $TOL of $DELAY" near "$p50" "$DELAY" "$TOL"
    check "$r.json measured_delay_s.$key.count = ${cnt:-?} >= $MIN_SAMPLES" ge "$cnt" "$MIN_SAMPLES"
    SUMMARY_ROWS+=("$name $r $key.p50=$(fmt "$p50") $key.p99=$(fmt "$(jget "$j" "measured_delay_s.$key.p99")") count=$cnt safe_hold_entries=$(jget "$j" safe_hold_entries) mode_at_end=$(jget "$j" mode_at_end)")
  done
  j="$dir/channel.json"
  check "channel.json clock_sync = $clock" eq "$(jget "$j" clock_sync)" "$clock"
  v=$(jget "$j" stopped_by); check "channel.json stopped_by = duration (got ${v:-?})" eq "$v" duration
  for d in forward backward; do
    v=$(jget "$j" "$d.forwarded"); check "channel.json $d.forwarded = ${v:-?} >= $MIN_SAMPLES" ge "$v" "$MIN_SAMPLES"
    v=$(jget "$j" "$d.dropped"); check "channel.json $d.dropped = 0 (got ${v:-?})" eq "$v" 0
    SUMMARY_ROWS+=("$name channel $d received=$(jget "$j" "$d.received") forwarded=$(jget "$j" "$d.forwarded") release_error_p99_us=$(jget "$j" "$d.release_error_us.p99")")
  done

  # The follower tracks the leader as in the batch simulator: `teleop merge` computes the
  # metrics from the two logs with the batch simulator's code, as `teleop run` does, and
  # writes summary.json and the merged CSV beside them.
  local track dtrack rows
  if "$BIN_DIR/teleop" merge "$dir" --config "$CONFIG" "${DELAY_SETS[@]}" \
      --set "runtime.clock_sync=$clock" --duration "$DURATION" >"$dir/merge.log" 2>&1; then
    track=$(jget "$dir/summary.json" "controllers.$CONTROLLER.rms_tracking_error")
    dtrack=$(jget "$dir/summary.json" "controllers.$CONTROLLER.rms_delayed_tracking_error")
    rows=$(( $(wc -l <"$dir/$CONTROLLER.csv") - 1 ))
    check "rms ‖ql − qf‖ = $track rad over $rows merged rows, within $TRACK_TOL of teleop sim's $SIM_TRACK" \
      rel_near "$track" "$SIM_TRACK" "$TRACK_TOL"
    check "rms ‖ql_rx − qf‖ = $dtrack rad, within $TRACK_TOL of teleop sim's $SIM_DTRACK" \
      rel_near "$dtrack" "$SIM_DTRACK" "$TRACK_TOL"
    SUMMARY_ROWS+=("$name tracking rms_tracking_error=$track rms_delayed_tracking_error=$dtrack (teleop sim: $(fmt "$SIM_TRACK"), $(fmt "$SIM_DTRACK"))")
  else
    check "teleop merge $dir: $(tail -1 "$dir/merge.log")" false
  fi

  # The traffic went over the veths and the bridge: each host sent at least one packet per
  # control period on its veth (the channel two: to the follower and to the leader).
  local need
  for r in "${ROLES[@]}"; do
    need=$MIN_SAMPLES; [ "$r" = channel ] && need=$((2 * MIN_SAMPLES))
    v=$(( tx1[$r] - tx0[$r] ))
    check "veth-$r sent $v packets >= $need (bridge port sw-$r delivered $(( sw1[$r] - sw0[$r] )) to it; lo sent $(( lo1[$r] - lo0[$r] )))" \
      ge "$v" "$need"
    SUMMARY_ROWS+=("$name traffic $r veth_tx=$v lo_tx=$(( lo1[$r] - lo0[$r] ))")
  done
}

for c in "${CASE_LIST[@]}"; do
  case "$c" in
    sync) run_case sync synchronized ;;
    none) run_case none none ;;
  esac
done

{
  echo "deploy/netns/run.sh $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "scenario $CONFIG, duration $DURATION s, constant delay $DELAY s both ways, domain $DOMAIN"
  echo "hosts: leader ${ADDR[leader]}, channel ${ADDR[channel]}, follower ${ADDR[follower]}"
  printf '%s\n' "${SUMMARY_ROWS[@]}"
  echo "failed checks: $FAILS"
} >"$OUT/summary.txt"
echo
echo "summary:"
sed -n '4,$p' "$OUT/summary.txt" | sed 's/^/  /'
if [ "$FAILS" -eq 0 ]; then
  echo "PASS"
  exit 0
fi
echo "FAIL: $FAILS check(s) failed"
exit 1
