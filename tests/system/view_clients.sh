#!/usr/bin/env bash
# `teleop view` checked by a client nobody here wrote (docs/testing.md, "Live view"): two
# servers on a domain of their own, one at the default 100 Hz, one at 1000 Hz with a 64 KiB
# client buffer; a port in use is refused (exit 2 naming it); during a short `teleop run`,
# tests/js/view_client.mjs (@foxglove/ws-protocol's FoxgloveClient) measures the decimated
# rate and decodes every message (the state samples then held to the run's CSV logs, waves
# included: the run uses the wave controller), a client vanishes mid-run, and a client that
# never reads sits on the second server. Then the run has exited 0, both servers exit 0 on SIGINT, and
# the second one's drop counter rose while the stalled client's queue stayed within its bound.
# Then a third server during a `teleop run --device both`: tests/js/view_device_client.mjs
# finds the device boundary's channels advertised, decodes each and the measured_js samples
# are held to teleop-device's CSV logs.
# VIEW_TEST_CLIENT_BUFFER=BYTES sets that bound (a huge one shows the RSS check failing).
#   view_clients.sh BIN_DIR NODE_MODULES [TRANSPORT]   (cyclonedds, the default, or fastdds)
set -euo pipefail
bin=$1
modules=$2
transport=${3:-cyclonedds}
src=$(cd "$(dirname "$0")/../.." && pwd)
command -v node >/dev/null || { echo "view_clients: node not installed: skipped"; exit 77; }
[ -d "$modules/@foxglove/ws-protocol" ] || { echo "view_clients: $modules lacks @foxglove/ws-protocol (npm ci)"; exit 1; }
export CYCLONEDDS_URI="file://$src/config/dds/loopback.xml"
export TELEOP_FASTDDS_PROFILES="$src/config/dds/fastdds-loopback.xml"
export NODE_PATH=$modules
tmp=$(mktemp -d)
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$tmp"' EXIT
domain=$((200 + $$ % 30))  # under the teleop_dds_domains lock: the DDS tests run one at a time
fail() { echo "view_clients: FAILED: $*"; exit 1; }
bound=${VIEW_TEST_CLIENT_BUFFER:-65536}  # the stalled server's --client-buffer

# Starts `teleop view` on a free port (--port 0) and prints the port it reports.
start_view() {
  local log=$1
  shift
  "$bin/teleop" view --domain "$domain" --transport "$transport" --port 0 --stats-every 0.5 "$@" \
    2>"$log" &
  pids+=($!)
  for _ in $(seq 100); do
    port=$(sed -n 's|.*at ws://127.0.0.1:\([0-9]*\) .*|\1|p' "$log")
    [ -n "$port" ] && return 0
    sleep 0.1
  done
  cat "$log"
  fail "teleop view did not say where it serves"
}

start_view "$tmp/view1.log"
port1=$port
view1=${pids[-1]}
start_view "$tmp/view2.log" --rate 1000 --client-buffer "$bound"
port2=$port
view2=${pids[-1]}
echo "== servers on ports $port1 (100 Hz) and $port2 (1000 Hz, $bound-byte client buffer), domain $domain over $transport"

echo "== a port in use"
set +e
"$bin/teleop" view --domain "$domain" --port "$port1" --duration 1 2>"$tmp/inuse.err"
rc=$?
set -e
cat "$tmp/inuse.err"
[ "$rc" = 2 ] || fail "--port $port1 in use exited $rc, expected 2"
grep -q "127.0.0.1:$port1" "$tmp/inuse.err" || fail "the error does not name 127.0.0.1:$port1"

echo "== a 9 s run with FoxgloveClient, a vanishing client and a stalled one"
node "$src/tests/js/view_client.mjs" "ws://127.0.0.1:$port1" 100 "ws://127.0.0.1:$port2" \
  "$view2" "$tmp/client.json" "$src/deploy/foxglove/teleop-layout.json" >"$tmp/client.log" 2>&1 &
client=$!
sleep 1  # subscribed before the programs start
# The wave controller (delay_gain off), so that the wave on the wire is not zero and the client's
# decoded waves can be held to the CSV (check_recording.js --view).
"$bin/teleop" run "$src/config/paper.json" --domain "$domain" --duration 9 --transport "$transport" --out "$tmp/run" \
  --set 'controller={"type":"wave","kd":5.0,"kb":10.0,"B":25.0,"wave":{"b":2.0,"delay_gain":"off"}}' \
  >"$tmp/run.log" 2>&1 || { cat "$tmp/run.log"; fail "teleop run exited $? beside the view clients"; }
client_rc=0
wait "$client" || client_rc=$?
cat "$tmp/client.log"
[ "$client_rc" = 0 ] || fail "view_client.mjs (see above)"
node "$src/tests/js/check_recording.js" --view "$tmp/client.json" "$tmp/run" || fail "the view's samples against the CSV logs"
for v in "$view1" "$view2"; do kill -INT "$v"; done
wait "$view1" || { cat "$tmp/view1.log"; fail "teleop view (100 Hz) exited $?"; }
wait "$view2" || { cat "$tmp/view2.log"; fail "teleop view (stalled client) exited $?"; }
tail -n 12 "$tmp/view1.log"
tail -n 12 "$tmp/view2.log"

echo "== the stalled client: drops counted and rising, its queue within $bound bytes"
drops=$(sed -n 's/.*connections (.* refused), sent [0-9]*, dropped \([0-9]*\)$/\1/p' "$tmp/view2.log")
first=$(echo "$drops" | awk '$1 > 0 {print; exit}')
last=$(echo "$drops" | tail -n 1)
[ -n "$first" ] && [ "$last" -gt "$first" ] || fail "drop counter did not rise: $(echo $drops)"
peak=$(sed -n 's/.*client .* gone: .*dropped [1-9][0-9]*, peak queue \([0-9]*\) bytes$/\1/p' "$tmp/view2.log" | sort -n | tail -n 1)
[ -n "$peak" ] && [ "$peak" -le "$bound" ] || fail "stalled client's peak queue ${peak:-?} bytes (bound $bound)"
grep -q "received [1-9]" "$tmp/view1.log" || fail "view1 received nothing"

echo "== a teleop run --device both: the device boundary's rt/ topics served and decoded"
start_view "$tmp/view3.log"
view3=${pids[-1]}
node "$src/tests/js/view_device_client.mjs" "ws://127.0.0.1:$port" 100 "$tmp/device_client.json" \
  >"$tmp/device_client.log" 2>&1 &
client=$!
sleep 1
# controller.B = 1 as test_device_runs has it (the paper's gains are unstable behind the boundary).
"$bin/teleop" run "$src/config/paper.json" --domain "$domain" --duration 6 --transport "$transport" \
  --device both --set controller.B=1 --out "$tmp/devrun" >"$tmp/devrun.log" 2>&1 ||
  { cat "$tmp/devrun.log"; fail "teleop run --device both exited $? beside the view client"; }
client_rc=0
wait "$client" || client_rc=$?
cat "$tmp/device_client.log"
[ "$client_rc" = 0 ] || fail "view_device_client.mjs (see above)"
node "$src/tests/js/check_recording.js" --view-device "$tmp/device_client.json" "$tmp/devrun" ||
  fail "the view's measured_js against teleop-device's CSV logs"
kill -INT "$view3"
wait "$view3" || { cat "$tmp/view3.log"; fail "teleop view (device run) exited $?"; }
grep "measured_js" "$tmp/view3.log" || true
echo "view_clients: passed (drops $first -> $last, peak queue $peak bytes; device channels decoded)"
