#!/usr/bin/env bash
# The installed package as another project uses it (ctest install_example; issue 11):
# installs this build to a temporary prefix, builds examples/custom_controller/ against it
# with find_package(teleop CONFIG), and runs the example's plugin through the installed
# `teleop sim`, `teleop check` and a short distributed `teleop run` (the three installed
# programs over loopback DDS), and its linked program spring_sim. Asserts on what they
# print and write. Exit 0 pass, 1 a check failed.
#   tests/system/install_example.sh BUILD_DIR SOURCE_DIR [WORK_DIR]
set -u -o pipefail
BUILD=$1
SRC=$2
WORK=${3:-}
if [ -z "$WORK" ]; then
  WORK=$(mktemp -d "${TMPDIR:-/tmp}/teleop-install-example.XXXXXX")
  trap 'rm -rf -- "$WORK"' EXIT
fi
mkdir -p "$WORK"
PREFIX=$WORK/prefix
EX=$WORK/example
EXSRC=$SRC/examples/custom_controller
CHECKS=$SRC/tests/system/install_example_checks.py
CMAKE=${CMAKE:-cmake}  # ctest passes the cmake that configured the build
FAILS=0
fail() { echo "FAIL: $*"; FAILS=$((FAILS + 1)); }
step() { echo "== $*"; }
run() {  # run LOG command...: fails the test (and stops) when the command fails
  local log=$1; shift
  "$@" >"$log" 2>&1 || { local rc=$?; echo "FAIL: $* (exit $rc):"; tail -30 "$log"; exit 1; }
}

step "install to $PREFIX"
run "$WORK/install.log" "$CMAKE" --install "$BUILD" --prefix "$PREFIX"
for f in bin/teleop bin/teleop-leader bin/teleop-follower bin/teleop-channel \
         include/teleop/config/registry.hpp include/teleop/runtime/program.hpp \
         lib/cmake/teleop/teleopConfig.cmake lib/cmake/teleop/teleopConfigVersion.cmake \
         lib/cmake/teleop/teleopTargets.cmake share/teleop/config/dds/loopback.xml \
         share/teleop/config/paper.json; do
  [ -e "$PREFIX/$f" ] || fail "not installed: $f"
done

step "the installed surface: public headers only, nothing that needs CLI11"
# The runtime's internals stay beside their sources (docs/architecture.md, "Installing").
for f in runtime/csv_log_writer.hpp runtime/latency_histogram.hpp runtime/channel_core.hpp \
         runtime/peer_protocol.hpp runtime/program_bus.hpp util/file_input.hpp \
         util/number_text.hpp util/numeric_csv.hpp util/hot_clones.hpp model/urdf_check.hpp \
         runtime/recorder.hpp runtime/foxglove_feed.hpp runtime/foxglove_protocol.hpp \
         runtime/foxglove_server.hpp runtime/ros2_messages.hpp; do
  [ -e "$PREFIX/include/teleop/$f" ] && fail "a private header is installed: include/teleop/$f"
done
grep -rl '#include <CLI/' "$PREFIX/include" && fail "an installed header includes CLI11"
# The installed package needs only what its public headers include: each of their teleop/
# includes is installed too (a public header that includes a private one fails here).
while IFS= read -r h; do
  for inc in $(grep -oE '#include [<"]teleop/[^">]+' "$h" | sed -E 's/#include [<"]//'); do
    [ -e "$PREFIX/include/$inc" ] || fail "${h#"$PREFIX"/} includes $inc, which is not installed"
  done
done < <(find "$PREFIX/include/teleop" -name '*.hpp')
grep -lE 'find_dependency\(CLI11|CLI11::' "$PREFIX"/lib/cmake/teleop/*.cmake &&
  fail "the installed package needs CLI11"

step "configure and build examples/custom_controller against it"
launcher=()
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
# The build's own compiler and linker flags (ctest passes them; empty in a plain build).
flags=()
[ -n "${TELEOP_EXAMPLE_CXX_FLAGS:-}" ] && flags+=(-DCMAKE_CXX_FLAGS="$TELEOP_EXAMPLE_CXX_FLAGS")
[ -n "${TELEOP_EXAMPLE_LINKER_FLAGS:-}" ] &&
  flags+=(-DCMAKE_EXE_LINKER_FLAGS="$TELEOP_EXAMPLE_LINKER_FLAGS"
          -DCMAKE_SHARED_LINKER_FLAGS="$TELEOP_EXAMPLE_LINKER_FLAGS")
run "$WORK/example-configure.log" "$CMAKE" -S "$EXSRC" -B "$EX" -DCMAKE_PREFIX_PATH="$PREFIX" \
  "${launcher[@]}" "${flags[@]}"
run "$WORK/example-build.log" "$CMAKE" --build "$EX" -j2
PLUGIN=$EX/custom_types.so
[ -f "$PLUGIN" ] || fail "no plugin $PLUGIN"

T=$PREFIX/bin/teleop
CFG=$PREFIX/share/teleop/config/paper.json
TRI=(--set "delay.forward=@$EXSRC/triangle.json" --set "delay.backward=@$EXSRC/triangle.json")

step "teleop sim --plugin: spring with the defaults is p_d, with another stiffness it is not"
run "$WORK/sim.log" "$T" sim "$CFG" --plugin "$PLUGIN" --controller p_d,spring --duration 4 \
  "${TRI[@]}" --quiet --out "$WORK/sim"
run "$WORK/sim20.log" "$T" sim "$CFG" --plugin "$PLUGIN" --controller spring --duration 4 \
  "${TRI[@]}" --set 'controller.spring={"stiffness": 20}' --quiet --out "$WORK/sim20"
python3 "$CHECKS" sim "$WORK" || FAILS=$((FAILS + 1))

step "errors: an unknown type without the plugin, a bad parameter, a missing plugin (exit 2)"
expect_2() {  # expect_2 WHAT PATTERN command...
  local what=$1 pat=$2 out rc; shift 2
  out=$("$@" 2>&1); rc=$?
  [ "$rc" = 2 ] || fail "$what: exit $rc, expected 2: $out"
  grep -q -- "$pat" <<<"$out" || fail "$what: no '$pat' in: $out"
}
expect_2 "no plugin" 'controller.type: expected one of' "$T" sim "$CFG" --set controller.type=spring --quiet --out "$WORK/x"
expect_2 "bad stiffness" 'controller.spring.stiffness: expected a number in (0, ' \
  "$T" sim "$CFG" --plugin "$PLUGIN" --set 'controller.spring={"stiffness": -1}' --quiet --out "$WORK/x"
expect_2 "bad triangle" 'delay.forward.period' "$T" sim "$CFG" --plugin "$PLUGIN" \
  --set 'delay.forward={"type":"triangle","low":0,"high":1,"period":1}' --quiet --out "$WORK/x"
expect_2 "missing plugin" 'plugin /nonexistent.so' "$T" sim "$CFG" --plugin /nonexistent.so --quiet --out "$WORK/x"
expect_2 "teleop-leader missing plugin" 'plugin /nonexistent.so' "$PREFIX/bin/teleop-leader" \
  --config "$CFG" --domain 1 --out "$WORK/x" --plugin /nonexistent.so

step "teleop check --plugin"
out=$("$T" check "$CFG" --plugin "$PLUGIN" --controller spring "${TRI[@]}" 2>&1)
grep -q "triangle 0.05 .. 0.25 s, period 2 s" <<<"$out" || fail "teleop check: no triangle profile: $out"
grep -q "spring .*FAILS: Theorem 1 gives no bound" <<<"$out" || fail "teleop check: $out"

step "the linked program spring_sim (teleop::core) agrees with teleop sim"
out=$("$EX/spring_sim" "$CFG" duration=4 "delay.forward=@$EXSRC/triangle.json" \
      "delay.backward=@$EXSRC/triangle.json" 2>&1) || fail "spring_sim: $out"
want=$(python3 "$CHECKS" rms "$WORK")
grep -q "rms_tracking_error $want rad" <<<"$out" || fail "spring_sim says '$out', teleop sim $want"

step "teleop run --plugin: the three installed programs with the plugin's types over DDS"
DOMAIN=$((100 + $$ % 100))  # 100..199: none of the other DDS tests' domains (20..99, 64)
unset CYCLONEDDS_URI  # the installed teleop run must find <prefix>/share/teleop/config/dds/loopback.xml
"$T" run "$CFG" --plugin "$PLUGIN" --controller spring --duration 4 "${TRI[@]}" \
  --domain "$DOMAIN" --out "$WORK/run" >"$WORK/run.log" 2>&1 ||
  { fail "teleop run exited $?:"; tail -30 "$WORK/run.log"; }
grep -q "DDS domain $DOMAIN, file://$PREFIX/share/teleop/config/dds/loopback.xml" "$WORK/run.log" ||
  fail "teleop run did not use the installed loopback.xml on domain $DOMAIN: $(head -3 "$WORK/run.log")"
python3 "$CHECKS" run "$WORK" || FAILS=$((FAILS + 1))

if [ "$FAILS" -eq 0 ]; then echo PASS; exit 0; fi
echo "FAIL: $FAILS check(s) failed (files in $WORK)"
trap - EXIT
exit 1
