# Shared by scripts/demo and scripts/test: install what is missing, then build.
# Sourced, not executed. Idempotent: a second run installs nothing and rebuilds only
# what changed.
set -euo pipefail

TELEOP_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TELEOP_BUILD="${TELEOP_BUILD:-$TELEOP_ROOT/build}"

# Debian 12 packages the project builds and runs with (docs/usage.md, "Dependencies").
TELEOP_PACKAGES=(
  build-essential cmake pkg-config
  libzstd-dev  # the MCAP recordings' chunk compression (docs/recording.md)
  libeigen3-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libbenchmark-dev
  cyclonedds-dev cyclonedds-tools
  libssl-dev openssl  # DDS Security: libcrypto for teleop pki and the credential checks (docs/security.md)
  gnuplot-nox
  python3  # scripts/check-citations (ctest citations)
  universal-ctags  # scripts/check-function-lengths (ctest function_lengths)
  docker-compose  # tests/system/test_deploy.cpp validates deploy/docker-compose.yml with it
  liborocos-kdl-dev libkdl-parser-dev liburdfdom-dev  # spatial arms from URDF (docs/models.md §8)
  libtinyxml2-dev  # the URDF's structure checked before urdfdom reads it (docs/models.md §8)
  libwebsocketpp-dev libasio-dev  # teleop view's Foxglove WebSocket server (docs/view.md)
  # msg/ → IDL of the device boundary (docs/devices.md, "Types"); rosidl's CLI imports yaml
  # and catkin_pkg, which Debian's rosidl-tools does not depend on (found in a bare image)
  rosidl-tools python3-rosidl python3-empy python3-yaml python3-catkin-pkg
)

# Fast DDS, the second transport (docs/transport.md; TELEOP_WITH_FASTDDS): the library, the
# type generator run at build time, and the Java runtime it needs.
TELEOP_PACKAGES+=(libfastrtps-dev fastddsgen default-jre-headless)
TELEOP_CMAKE_FASTDDS=(-DTELEOP_WITH_FASTDDS=ON)

# What only the tests add (scripts/test): libFuzzer and its runtimes for the fuzz ctests
# (scripts/fuzz), iproute2 for the three-namespace test (deploy/netns/run.sh), the Docker
# engine and debootstrap for the compose_demo test (scripts/compose-demo), mawk (Debian's
# default awk) for the debian_mirror test, which runs the scripts' awk with it, GNU parallel
# for the sharded sweep test (Sweep.GnuParallelShardsMatchTheSingleProcessTable, docs/sweep.md).
TELEOP_TEST_PACKAGES=(clang libclang-rt-14-dev iproute2 docker.io debootstrap mawk parallel)
# node and npm for the MCAP checks with others' readers (ctest mcap_clients, tests/js/; npm ci
# fetches the pinned packages). NodeSource's nodejs brings its own npm, which Debian's npm
# package would conflict with: npm only where it is missing.
TELEOP_TEST_PACKAGES+=(nodejs)
# tshark (and its dumpcap) for the device boundary's wire checks (ctest device_wire_*,
# docs/devices.md "Checked by"): a loopback capture decoded by Wireshark's RTPS dissector.
TELEOP_TEST_PACKAGES+=(tshark)
command -v npm >/dev/null 2>&1 || TELEOP_TEST_PACKAGES+=(npm)
# deploy/slurm/run-single-node.sh only: a one-node Slurm (slurmctld, slurmd, munge) to run
# the sweep job array of deploy/slurm/sweep.sbatch against (docs/sweep.md §5).
TELEOP_SLURM_PACKAGES=(slurm-wlm)

# teleop_install [PACKAGE...]: installs those of TELEOP_PACKAGES (or of the given list)
# that are missing.
teleop_install() {
  local missing=()
  local wanted=("$@")
  [ ${#wanted[@]} -gt 0 ] || wanted=("${TELEOP_PACKAGES[@]}")
  for p in "${wanted[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    echo "== packages: all present"
    return
  fi
  echo "== installing: ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

TELEOP_BUILD_TYPE=Release
TELEOP_CMAKE_ARGS=()

# teleop_sanitize address,undefined | thread: the next teleop_build goes to a folder of its
# own with the sanitizers on, and the tests run under options that make any report fatal.
teleop_sanitize() {
  local list="$1" flags
  TELEOP_BUILD="$TELEOP_ROOT/build-sanitize-${list//,/-}"
  # Every report of every process the tests start (the programs too) goes to a file of its
  # own here (log_path=…/<sanitizer>.<pid>): teleop_sanitized_ctest fails the run on any.
  TELEOP_SANITIZER_REPORTS="$TELEOP_BUILD/sanitizer-reports"
  TELEOP_SANITIZER="$list"
  local reports="$TELEOP_SANITIZER_REPORTS"
  case "$list" in
    address,undefined | undefined,address | address | undefined)
      flags="-fsanitize=$list -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
      # Eigen assumes glibc's malloc is 16-byte aligned except under ASan, where it pads and
      # frees by hand instead (Eigen/src/Core/util/Memory.h). Debian's KDL is built without
      # ASan, and its Eigen template calls bind to our instrumented instantiations: KDL's
      # plain-malloc'd vector was then freed as a hand-aligned one (a heap-buffer-overflow in
      # ChainIkSolverPos_LMA under teleop-cut-trajectory). ASan's malloc is 16-byte aligned on
      # x86-64, so Eigen's usual assumption holds and both sides agree.
      [[ "$list" == *address* ]] && flags+=" -DEIGEN_MALLOC_ALREADY_ALIGNED=1"
      # new_delete_type_mismatch=0: Debian's Fast DDS 2.9.1 deletes its statistics reader and
      # writer parts through a base of another size (RTPSReader/RTPSWriter destructors; 64 or
      # 88 bytes allocated, 56 deleted) every time an endpoint is deleted, inside the library.
      # Our own code has that class of bug checked at compile time (-Wdelete-non-virtual-dtor,
      # in -Wall, an error in the ordinary build).
      export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:new_delete_type_mismatch=0:log_path=$reports/asan"
      export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:log_path=$reports/ubsan"
      ;;
    thread)
      flags="-fsanitize=thread -fno-omit-frame-pointer"
      # ignore_noninstrumented_modules: no race reports from inside Debian's (uninstrumented)
      # DDS libraries, whose locks TSan still sees (tests/tsan.supp says why not
      # called_from_lib).
      export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:ignore_noninstrumented_modules=1:suppressions=$TELEOP_ROOT/tests/tsan.supp:log_path=$reports/tsan"
      ;;
    *)
      echo "scripts/test: --sanitize: expected address,undefined or thread, got '$list'" >&2
      exit 2
      ;;
  esac
  # g++ 12 warns falsely under the sanitizers' instrumentation (-Wmaybe-uninitialized in
  # libstdc++ headers): warnings are errors in the ordinary build only.
  TELEOP_WERROR="${TELEOP_WERROR:-OFF}"
  TELEOP_BUILD_TYPE=RelWithDebInfo
  TELEOP_CMAKE_ARGS=(-DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags"
                     -DTELEOP_BUILD_BENCH=OFF)
  echo "== sanitizers: $list in $TELEOP_BUILD"
}

# Not under sanitizers: the coverage-guided fuzz run (a clang build of its own, with ASan and
# UBSan already) and the compose demo (its image is built from the sources, uninstrumented).
TELEOP_SANITIZE_SKIP_LABELS="fuzz|compose"

# teleop_sanitized_ctest [CTEST ARGS...]: the tests of a sanitizer build, in two parts.
# 1. Everything but the `realtime` label: must pass.
# 2. The `realtime` tests (the real programs at 1 kHz; their assertions include timing
#    figures): run, each once more if it fails; a failure that is left is listed as a
#    missed timing figure and fails the run only with TELEOP_SANITIZE_STRICT=1, since an
#    instrumented binary (2-15x slower) cannot promise 1 kHz on a small or busy machine.
# Then any sanitizer report from either part, of any process, fails the run.
teleop_sanitized_ctest() {
  rm -rf "$TELEOP_SANITIZER_REPORTS"
  mkdir -p "$TELEOP_SANITIZER_REPORTS"
  local rc=0 realtime_rc=0 skip="$TELEOP_SANITIZE_SKIP_LABELS"
  echo "== running tests under $TELEOP_SANITIZER: all but the realtime label"
  ctest --output-on-failure -j"$(nproc)" -LE "realtime|$skip" "$@" || rc=$?
  local missed=()
  if ctest -N -L realtime -LE "$skip" "$@" | grep -q "Total Tests: [1-9]"; then
    echo "== running the realtime tests under $TELEOP_SANITIZER (a failure is retried once)"
    # The list of failures must be this part's own, not left over from the first.
    rm -f Testing/Temporary/LastTestsFailed.log
    ctest --output-on-failure --repeat until-pass:2 -L realtime -LE "$skip" "$@" || realtime_rc=$?
    if [ "$realtime_rc" -ne 0 ]; then
      [ -f Testing/Temporary/LastTestsFailed.log ] || { echo "scripts/test: ctest failed ($realtime_rc) and named no test" >&2; return 1; }
      mapfile -t missed < <(cut -d: -f2- Testing/Temporary/LastTestsFailed.log)
    fi
  fi
  local reports=()
  mapfile -t reports < <(find "$TELEOP_SANITIZER_REPORTS" -type f | sort)
  echo "== $TELEOP_SANITIZER: ${#reports[@]} sanitizer report(s) in $TELEOP_SANITIZER_REPORTS"
  local f
  for f in "${reports[@]}"; do
    echo "---- $f"
    head -n 60 "$f"
  done
  if [ ${#missed[@]} -gt 0 ]; then
    echo "== $TELEOP_SANITIZER: ${#missed[@]} realtime test(s) failed twice without a sanitizer report"
    echo "   (timing under instrumentation; they must pass in the ordinary build):"
    printf '   %s\n' "${missed[@]}"
  fi
  [ ${#reports[@]} -eq 0 ] || return 1
  [ "$rc" -eq 0 ] || return "$rc"
  if [ ${#missed[@]} -gt 0 ] && [ "${TELEOP_SANITIZE_STRICT:-0}" = "1" ]; then
    return 1
  fi
  return 0
}

teleop_build() {
  echo "== building in $TELEOP_BUILD"
  # Warnings are errors here (the tree is kept warning-free on Debian 12's g++ 12);
  # TELEOP_WERROR=OFF in the environment builds anyway with another compiler.
  cmake -S "$TELEOP_ROOT" -B "$TELEOP_BUILD" -DCMAKE_BUILD_TYPE="$TELEOP_BUILD_TYPE" \
    -DTELEOP_WERROR="${TELEOP_WERROR:-ON}" "${TELEOP_CMAKE_FASTDDS[@]}" "${TELEOP_CMAKE_ARGS[@]}" >/dev/null
  cmake --build "$TELEOP_BUILD" -j"$(nproc)"
}

# DDS never leaves loopback here (docs/system.md, "DDS configuration").
export CYCLONEDDS_URI="file://$TELEOP_ROOT/config/dds/loopback.xml"
export TELEOP_FASTDDS_PROFILES="$TELEOP_ROOT/config/dds/fastdds-loopback.xml"
