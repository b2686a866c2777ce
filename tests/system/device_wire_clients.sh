#!/usr/bin/env bash
# The device boundary's wire checked by clients nobody here wrote (issue 24; docs/devices.md,
# "Checked by"). On a domain of its own, on loopback, while dumpcap captures that domain's RTPS
# ports on lo: device_probe (the project's Cyclone DDS DeviceBus) publishes known JointState and
# WrenchStamped samples to ros2_fastdds_reader (plain Fast DDS on fastddsgen -typeros2 types).
#   (a) tshark decodes the capture: discovery names the rt/ topics and ROS 2's type names;
#   (b) the Fast DDS reader received the samples with exactly the values written;
#   (c) @foxglove/rosmsg2-serialization decodes the captured CDR payloads against msg/ with
#       exactly those values (tests/js/check_device_wire.js).
#   device_wire_clients.sh TEST_BIN_DIR NODE_MODULES
set -euo pipefail
bin=$1
modules=$2
src=$(cd "$(dirname "$0")/../.." && pwd)
skip() { echo "device_wire_clients: $*: skipped"; exit 77; }
fail() { echo "device_wire_clients: FAILED: $*"; exit 1; }
for tool in dumpcap tshark node; do command -v $tool >/dev/null || skip "$tool not installed"; done
[ -d "$modules/@foxglove/rosmsg2-serialization" ] || fail "$modules lacks @foxglove/rosmsg2-serialization (npm ci)"
export CYCLONEDDS_URI="file://$src/config/dds/loopback.xml"
profiles="$src/config/dds/fastdds-loopback.xml"
tmp=$(mktemp -d)
cap_pid=""
cleanup() {
  [ -z "$cap_pid" ] || kill "$cap_pid" 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT
domain=$((200 + $$ % 30))  # under the teleop_dds_domains lock: the DDS tests run one at a time
port=$((7400 + 250 * domain))  # the RTPS ports of the domain (RTPS 2.x port mapping)
topics="rt/teleop/pair0/follower"

echo "== capturing udp ports $port-$((port + 249)) on lo (domain $domain)"
dumpcap -q -i lo -f "udp portrange $port-$((port + 249))" -w "$tmp/cap.pcapng" 2>"$tmp/dumpcap.log" &
cap_pid=$!
for _ in $(seq 50); do
  [ -s "$tmp/cap.pcapng" ] && break
  kill -0 "$cap_pid" 2>/dev/null || { cat "$tmp/dumpcap.log"; skip "dumpcap cannot capture on lo"; }
  sleep 0.1
done
[ -s "$tmp/cap.pcapng" ] || fail "dumpcap wrote nothing in 5 s"

echo "== device_probe (Cyclone DDS) → ros2_fastdds_reader (Fast DDS, fastddsgen -typeros2)"
"$bin/ros2_fastdds_reader" --domain "$domain" --js-topic "$topics/measured_js" \
  --cf-topic "$topics/measured_cf" --profiles "$profiles" --count 100 \
  >"$tmp/reader.csv" 2>"$tmp/reader.err" &
reader=$!
"$bin/device_probe" --transport cyclonedds --domain "$domain" --count 300 >"$tmp/probe.csv" \
  || fail "device_probe exited $?"
wait "$reader" || { cat "$tmp/reader.err"; fail "ros2_fastdds_reader exited $?"; }
cat "$tmp/reader.err"
sleep 0.5
kill -INT "$cap_pid"
wait "$cap_pid" || true
cap_pid=""

echo "== (a) tshark: discovery of the rt/ topics with ROS 2's type names"
# The SEDP publications and subscriptions writers (entity ids 0x3c2, 0x4c2).
tshark -r "$tmp/cap.pcapng" -Y 'rtps.sm.wrEntityId == 0x000003c2 || rtps.sm.wrEntityId == 0x000004c2' \
  -T fields -e rtps.param.topicName -e rtps.param.typeName >"$tmp/discovery.tsv" 2>/dev/null
for want in "$topics/measured_js" "$topics/measured_cf" "$topics/operating_state" \
  "sensor_msgs::msg::dds_::JointState_" "geometry_msgs::msg::dds_::WrenchStamped_" \
  "crtk_msgs::msg::dds_::OperatingState_"; do
  grep -qF "$want" "$tmp/discovery.tsv" || { cat "$tmp/discovery.tsv"; fail "tshark shows no $want in discovery"; }
  echo "tshark: $want"
done

echo "== (b) the Fast DDS reader's samples are the values written"
n=$(grep -c "" "$tmp/reader.csv")
[ "$n" -eq 200 ] || fail "ros2_fastdds_reader printed $n samples, expected 100 of each type"
missing=$(grep -vxFf "$tmp/probe.csv" "$tmp/reader.csv" | head -3 || true)
[ -z "$missing" ] || fail "samples device_probe did not write: $missing"
echo "ros2_fastdds_reader: $n samples, each a line device_probe wrote"

echo "== (c) @foxglove/rosmsg2-serialization decodes the captured payloads"
# User data only: not the SPDP (0x100c2) nor the SEDP writers.
tshark -r "$tmp/cap.pcapng" -Y 'rtps.issueData && !(rtps.sm.wrEntityId == 0x000100c2) && !(rtps.sm.wrEntityId == 0x000003c2) && !(rtps.sm.wrEntityId == 0x000004c2)' \
  -T fields -e rtps.param.topicName -e rtps.param.serialize.encap_kind -e rtps.issueData \
  >"$tmp/payloads.tsv" 2>/dev/null
NODE_PATH=$modules node "$src/tests/js/check_device_wire.js" "$src/msg" "$tmp/payloads.tsv" "$tmp/probe.csv"
echo "device_wire_clients: passed"
