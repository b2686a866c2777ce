# Shared by scripts/demo and scripts/test: install what is missing, then build.
# Sourced, not executed. Idempotent: a second run installs nothing and rebuilds only
# what changed.
set -euo pipefail

TELEOP_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
TELEOP_BUILD="${TELEOP_BUILD:-$TELEOP_ROOT/build}"

# Debian 12 packages the project builds and runs with (README "Dependencies").
TELEOP_PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libbenchmark-dev
  cyclonedds-dev cyclonedds-tools
  gnuplot-nox
  python3  # scripts/check-citations (ctest citations)
  docker-compose  # tests/test_deploy.cpp validates deploy/docker-compose.yml with it
)

teleop_install() {
  local missing=()
  for p in "${TELEOP_PACKAGES[@]}"; do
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

teleop_build() {
  echo "== building in $TELEOP_BUILD"
  # Warnings are errors here (the tree is kept warning-free on Debian 12's g++ 12);
  # TELEOP_WERROR=OFF in the environment builds anyway with another compiler.
  cmake -S "$TELEOP_ROOT" -B "$TELEOP_BUILD" -DCMAKE_BUILD_TYPE=Release \
    -DTELEOP_WERROR="${TELEOP_WERROR:-ON}" >/dev/null
  cmake --build "$TELEOP_BUILD" -j"$(nproc)"
}

# DDS never leaves loopback here (docs/system.md, "DDS configuration").
export CYCLONEDDS_URI="file://$TELEOP_ROOT/config/dds/loopback.xml"
