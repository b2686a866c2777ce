#!/usr/bin/env bash
# The recording checked by clients nobody here wrote (docs/testing.md, "Recording"): a short
# `teleop run` on a domain of its own, recorded by `teleop record` and stopped with SIGINT, read
# by @mcap/core and decoded by @foxglove/rosmsg2-serialization (tests/js/check_recording.js);
# then a recorder killed with SIGKILL mid-run: its file is read by the project's reader and by
# @mcap/core's stream reader up to the last complete chunk; an --out that is a directory; and
# `teleop run --record`'s DIR/run.mcap read by the same checks; then recorded runs of the wave
# and tdpa controllers, whose waves and port energies are checked against their CSV logs; every
# recording's joint_states, and a `teleop run --device both --record` whose device-boundary
# topics (measured_js, servo_jf, measured_cf, operating_state) are held to teleop-device's logs.
#   mcap_clients.sh BIN_DIR NODE_MODULES [TRANSPORT]   (cyclonedds, the default, or fastdds)
set -euo pipefail
bin=$1
modules=$2
transport=${3:-cyclonedds}
src=$(cd "$(dirname "$0")/../.." && pwd)
command -v node >/dev/null || { echo "mcap_clients: node not installed: skipped"; exit 77; }
[ -d "$modules/@mcap/core" ] || { echo "mcap_clients: $modules lacks @mcap/core (npm ci)"; exit 1; }
export CYCLONEDDS_URI="file://$src/config/dds/loopback.xml"
export TELEOP_FASTDDS_PROFILES="$src/config/dds/fastdds-loopback.xml"
export NODE_PATH=$modules
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
domain=$((200 + $$ % 30))  # under the teleop_dds_domains lock: the DDS tests run one at a time
fail() { echo "mcap_clients: FAILED: $*"; exit 1; }

echo "== a 3 s run on domain $domain over $transport, recorded until SIGINT"
"$bin/teleop" record --domain "$domain" --transport "$transport" --out "$tmp/rec.mcap" 2>"$tmp/rec.log" &
rec=$!
sleep 1  # the recorder's readers exist before the programs start
"$bin/teleop" run "$src/config/paper.json" --domain "$domain" --duration 3 --transport "$transport" --out "$tmp/run" \
  >"$tmp/run.log" 2>&1 || { cat "$tmp/run.log"; fail "teleop run"; }
kill -INT "$rec"
wait "$rec" || { cat "$tmp/rec.log"; fail "teleop record exited $?"; }
cat "$tmp/rec.log"
"$bin/teleop" record --check "$tmp/rec.mcap" || fail "teleop record --check of a closed file"
node "$src/tests/js/check_recording.js" "$tmp/rec.mcap" "$tmp/run" "$tmp/rec.log"

echo "== a recorder killed with SIGKILL during a run"
"$bin/teleop" record --domain "$domain" --transport "$transport" --chunk-ms 100 --out "$tmp/killed.mcap" 2>/dev/null &
rec=$!
sleep 1
"$bin/teleop" run "$src/config/paper.json" --domain "$domain" --duration 3 --transport "$transport" --out "$tmp/run2" \
  >"$tmp/run2.log" 2>&1 &
run=$!
sleep 3.5
kill -KILL "$rec"
wait "$rec" 2>/dev/null || true
wait "$run" || fail "teleop run (second)"
set +e
"$bin/teleop" record --check "$tmp/killed.mcap" >"$tmp/check.out" 2>"$tmp/check.err"
rc=$?
set -e
cat "$tmp/check.out" "$tmp/check.err"
[ "$rc" = 2 ] || fail "--check of a killed recording exited $rc, expected 2"
grep -q "truncated" "$tmp/check.err" || fail "--check did not say truncated"
n=$(sed -n 's/.*profile ros2, \([0-9]*\) messages in.*/\1/p' "$tmp/check.out")
[ "${n:-0}" -gt 100 ] || fail "only ${n:-0} messages readable from the killed recording"
node "$src/tests/js/check_recording.js" --killed "$tmp/killed.mcap" "$n"

echo "== --out a directory"
set +e
"$bin/teleop" record --domain "$domain" --duration 1 --out "$tmp" 2>"$tmp/dir.err"
rc=$?
set -e
cat "$tmp/dir.err"
[ "$rc" = 2 ] || fail "--out DIR exited $rc, expected 2"
grep -q -- "$tmp" "$tmp/dir.err" || fail "the error does not name $tmp"
echo "== teleop run --record: the recorder as one more process of the run"
"$bin/teleop" run "$src/config/paper.json" --domain "$domain" --duration 3 --transport "$transport" --record \
  --out "$tmp/run3" >"$tmp/run3.log" 2>&1 || { cat "$tmp/run3.log"; fail "teleop run --record"; }
grep -q "wrote $tmp/run3/run.mcap: " "$tmp/run3.log" || { cat "$tmp/run3.log"; fail "no run.mcap reported"; }
"$bin/teleop" record --check "$tmp/run3/run.mcap" || fail "teleop record --check of run.mcap"
node "$src/tests/js/check_recording.js" "$tmp/run3/run.mcap" "$tmp/run3" "$tmp/run3/recorder.log"
echo "== teleop run --record of a wave and a tdpa run: their waves and port energies as the CSV gives them"
# delay_gain off (f = 1) and the observers only: the checks recompute both exactly from the CSV.
wave='controller={"type":"wave","kd":5.0,"kb":10.0,"B":25.0,"wave":{"b":2.0,"delay_gain":"off"}}'
tdpa='controller={"type":"tdpa","kd":5.0,"kb":10.0,"B":25.0,"tdpa":{"passivity_controller":"off"}}'
for ctl in wave tdpa; do
  "$bin/teleop" run "$src/config/paper.json" --domain "$domain" --duration 3 --transport "$transport" --record \
    --set "${!ctl}" --out "$tmp/$ctl" >"$tmp/$ctl.log" 2>&1 || { cat "$tmp/$ctl.log"; fail "teleop run --record ($ctl)"; }
  node "$src/tests/js/check_recording.js" "$tmp/$ctl/run.mcap" "$tmp/$ctl" "$tmp/$ctl/recorder.log"
done
echo "== teleop run --device both --record: the device boundary's rt/ topics beside the programs'"
# Five processes; controller.B = 1 as test_device_runs has it (the paper's gains are unstable
# behind the boundary's one tick). check_recording.js holds each device channel's count to
# teleop-device's and the endpoints' JSON and its values to <side>-device.csv.
"$bin/teleop" run "$src/config/paper.json" --domain "$domain" --duration 3 --transport "$transport" --record \
  --device both --set controller.B=1 --out "$tmp/dev" >"$tmp/dev.log" 2>&1 || { cat "$tmp/dev.log"; fail "teleop run --device both --record"; }
"$bin/teleop" record --check "$tmp/dev/run.mcap" | grep -q "/teleop/pair0/follower/measured_cf" || fail "no measured_cf channel in the device run's recording"
node "$src/tests/js/check_recording.js" "$tmp/dev/run.mcap" "$tmp/dev" "$tmp/dev/recorder.log"
echo "mcap_clients: passed"
