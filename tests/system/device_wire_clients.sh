#!/usr/bin/env bash
# The device boundary of a real run read by clients nobody here wrote (issue 24;
# docs/devices.md, "Checked by"). One run, three checks (each its own ctest):
#   device_wire_clients.sh run BIN_DIR TEST_BIN_DIR DIR
#     `teleop run --device both` (five processes: channel, both endpoints, two teleop-device)
#     on a domain of its own, on loopback, while dumpcap captures that domain's RTPS ports on
#     lo and ros2_fastdds_reader (plain Fast DDS on fastddsgen -typeros2 types) joins the
#     running deployment; everything into DIR (emptied first). Without dumpcap, tshark or node,
#     or when dumpcap cannot capture on lo, DIR/skipped says why and every check skips (77).
#   device_wire_clients.sh tshark DIR
#     tshark decodes the capture: every rt/ topic of both sides is announced in discovery
#     (SEDP) by a writer and a reader, with ROS 2's type names, and with no partition;
#   device_wire_clients.sh fastdds DIR
#     the Fast DDS reader's samples equal the devices' CSV logs (tests/js/check_device_wire.js);
#   device_wire_clients.sh rosmsg2 DIR NODE_MODULES
#     @foxglove/rosmsg2-serialization decodes the captured CDR payloads against msg/ with the
#     values of the same logs.
set -euo pipefail
mode=$1
src=$(cd "$(dirname "$0")/../.." && pwd)
skip() { echo "device_wire_clients: $*: skipped"; exit 77; }
fail() { echo "device_wire_clients: FAILED: $*"; exit 1; }
ns="rt/teleop/pair0"

run() {
  local bin=$1 test_bin=$2 dir=$3
  rm -rf "$dir"
  mkdir -p "$dir"
  for tool in dumpcap tshark node; do
    command -v $tool >/dev/null || { echo "$tool not installed" >"$dir/skipped"; skip "$tool not installed"; }
  done
  export CYCLONEDDS_URI="file://$src/config/dds/loopback.xml"
  export TELEOP_FASTDDS_PROFILES="$src/config/dds/fastdds-loopback.xml"
  local domain=$((200 + $$ % 30))  # under the teleop_dds_domains lock: one DDS test at a time
  local port=$((7400 + 250 * domain))  # the RTPS ports of the domain (RTPS 2.x port mapping)
  echo "== capturing udp ports $port-$((port + 249)) on lo (domain $domain)"
  dumpcap -q -i lo -f "udp portrange $port-$((port + 249))" -w "$dir/cap.pcapng" 2>"$dir/dumpcap.log" &
  local cap=$!
  trap "kill $cap 2>/dev/null || true" EXIT
  for _ in $(seq 50); do
    [ -s "$dir/cap.pcapng" ] && break
    if ! kill -0 "$cap" 2>/dev/null; then
      cat "$dir/dumpcap.log"
      echo "dumpcap cannot capture on lo" >"$dir/skipped"
      skip "dumpcap cannot capture on lo"
    fi
    sleep 0.1
  done
  [ -s "$dir/cap.pcapng" ] || fail "dumpcap wrote nothing in 5 s"
  echo "== ros2_fastdds_reader joins; teleop run --device both (3 s, controller.B = 1)"
  local side leaf topics=(--cf-topic "$ns/follower/measured_cf")
  for side in leader follower; do
    for leaf in measured_js servo_jf joint_states; do topics+=(--js-topic "$ns/$side/$leaf"); done
    topics+=(--os-topic "$ns/$side/operating_state")
  done
  # It reads until the run's writers are gone or SIGINT (or 40 s), everything it got on stdout.
  "$test_bin/ros2_fastdds_reader" --domain "$domain" "${topics[@]}" \
    --profiles "$TELEOP_FASTDDS_PROFILES" --count 1 --timeout-ms 40000 \
    >"$dir/reader.csv" 2>"$dir/reader.err" &
  local reader=$!
  # controller.B = 1: the paper's gains are unstable behind a one-tick boundary
  # (docs/control.md, "Gains behind the device boundary"; tests/system/test_device_runs.cpp).
  "$bin/teleop" run "$src/config/paper.json" --duration 3 --set controller.B=1 --device both \
    --domain "$domain" --out "$dir/run" >"$dir/run.log" 2>&1 || { cat "$dir/run.log"; fail "teleop run"; }
  sleep 0.5  # the last samples on their way
  kill -INT "$reader" 2>/dev/null || true  # if it has not seen every writer go yet
  local rc=0
  wait "$reader" || rc=$?
  cat "$dir/reader.err"
  [ "$rc" = 0 ] || fail "ros2_fastdds_reader exited $rc"
  sleep 0.5
  kill -INT "$cap"
  wait "$cap" || true
  trap - EXIT
  echo "device_wire_clients: run captured in $dir"
}

[ "$mode" = run ] && { run "$2" "$3" "$4"; exit 0; }
dir=$2
[ -f "$dir/skipped" ] && skip "$(cat "$dir/skipped")"
[ -f "$dir/run/summary.json" ] || fail "$dir holds no run (the fixture device_wire_run failed)"

case "$mode" in
  tshark)
    # SEDP: the DATA of the builtin publications (0x3c2) and subscriptions (0x4c2) writers.
    tshark -r "$dir/cap.pcapng" -Y 'rtps.sm.wrEntityId == 0x000003c2 || rtps.sm.wrEntityId == 0x000004c2' \
      -T json --no-duplicate-keys >"$dir/sedp.json" 2>"$dir/tshark.err" || { cat "$dir/tshark.err"; fail "tshark"; }
    node "$src/tests/js/check_device_discovery.js" "$dir/sedp.json" "$dir/run"
    ;;
  fastdds)
    node "$src/tests/js/check_device_wire.js" samples "$dir/run" "$dir/reader.csv"
    ;;
  rosmsg2)
    [ -d "$3/@foxglove/rosmsg2-serialization" ] || fail "$3 lacks @foxglove/rosmsg2-serialization (npm ci)"
    # User data only: not the SPDP (0x100c2) nor the SEDP writers.
    tshark -r "$dir/cap.pcapng" -Y 'rtps.issueData && !(rtps.sm.wrEntityId == 0x000100c2) && !(rtps.sm.wrEntityId == 0x000003c2) && !(rtps.sm.wrEntityId == 0x000004c2)' \
      -T fields -e rtps.param.topicName -e rtps.param.serialize.encap_kind -e rtps.issueData \
      >"$dir/payloads.tsv" 2>/dev/null
    NODE_PATH=$3 node "$src/tests/js/check_device_wire.js" payloads "$dir/run" "$src/msg" \
      "$dir/payloads.tsv"
    ;;
  *) fail "mode $mode: run, tshark, fastdds or rosmsg2" ;;
esac
echo "device_wire_clients $mode: passed"
