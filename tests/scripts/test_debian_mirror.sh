#!/usr/bin/env bash
# ctest debian_mirror: scripts/docker-lib.sh's debian_mirror and bootstrap_mirror (the mirror
# debootstrap makes the compose demos' base image from) on the apt source layouts of
# tests/data/apt/: deb822 only (the official Debian 12 image: no sources.list), one-line
# .list only, both, deb822 variants (lower-case fields, CRLF, several URIs, an inline key,
# deb-src, cdrom), neither (deb-src, Enabled: no, other suites) and no file at all, the last
# two with bootstrap_mirror's error. Run with mawk (Debian's default awk, which stops at the
# first input file that does not exist), and with every other awk installed (gawk, busybox).
# Usage: tests/scripts/test_debian_mirror.sh
set -u -o pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
SHIM=$(mktemp -d)
trap 'rm -rf "$SHIM"' EXIT
# The fixtures of tests/data/apt and, beside them, the one made here (a copy: the source tree
# is not written to).
DATA_OWN=$SHIM/apt
cp -r "$ROOT/tests/data/apt" "$DATA_OWN"
DATA=$DATA_OWN
fail() { echo "$*" >&2; exit 1; }  # docker-lib.sh's contract: the caller defines fail
# shellcheck source=scripts/docker-lib.sh
source "$ROOT/scripts/docker-lib.sh"  # puts /usr/bin first on PATH: the shim goes before it

ERRORS=0
check() {  # check AWK CASE EXPECTED_URI [SUITE] (EXPECTED_URI empty: none expected)
  local got rc
  got=$(debian_mirror "$DATA/$2" "${4:-bookworm}" 2>"$SHIM/err")
  rc=$?
  if [ -n "$3" ] && { [ "$rc" -ne 0 ] || [ "$got" != "$3" ]; }; then
    echo "FAIL [$1] $2 ${4:-bookworm}: expected $3, got '$got' (rc $rc; $(head -c 300 "$SHIM/err"))"
    ERRORS=$((ERRORS + 1))
  elif [ -z "$3" ] && { [ "$rc" -eq 0 ] || [ -n "$got" ]; }; then
    echo "FAIL [$1] $2 ${4:-bookworm}: expected no mirror and rc 1, got '$got' (rc $rc)"
    ERRORS=$((ERRORS + 1))
  else
    echo "ok   [$1] $2 ${4:-bookworm} -> ${got:-(none, rc $rc)}"
  fi
}
check_error() {  # check_error AWK CASE: bootstrap_mirror fails naming both formats
  local msg rc
  msg=$( (unset TELEOP_DEBIAN_MIRROR; bootstrap_mirror "$DATA/$2") 2>&1 >/dev/null)
  rc=$?
  if [ "$rc" -ne 1 ] || [[ "$msg" != *"no bookworm mirror found in $DATA/$2"* ]] ||
     [[ "$msg" != *"Suites: bookworm"* ]] || [[ "$msg" != *TELEOP_DEBIAN_MIRROR* ]]; then
    echo "FAIL [$1] $2: bootstrap_mirror rc $rc, message '$msg'"
    ERRORS=$((ERRORS + 1))
  else
    echo "ok   [$1] $2: bootstrap_mirror fails: ${msg:0:80}..."
  fi
  msg=$(TELEOP_DEBIAN_MIRROR=http://override.example/debian bootstrap_mirror "$DATA/$2")
  [ "$msg" = http://override.example/debian ] ||
    { echo "FAIL [$1] $2: TELEOP_DEBIAN_MIRROR not used (got '$msg')"; ERRORS=$((ERRORS + 1)); }
}

# What scripts/fresh-check writes into its container (official_apt_sources) reads back.
mkdir -p "$DATA_OWN/official/sources.list.d"
official_apt_sources http://official.example/debian http://official.example/debian-security \
  >"$DATA_OWN/official/sources.list.d/debian.sources"

AWKS=()
MAWK=$(command -v mawk) || { echo "mawk is not installed (apt-get install mawk)" >&2; exit 1; }
AWKS+=("$MAWK")
for a in gawk original-awk; do p=$(command -v "$a") && AWKS+=("$p"); done
BUSYBOX=$(command -v busybox) && "$BUSYBOX" awk 'BEGIN {}' 2>/dev/null && AWKS+=(busybox)
for a in "${AWKS[@]}"; do
  rm -f "$SHIM/awk"
  if [ "$a" = busybox ]; then
    printf '#!/bin/sh\nexec %s awk "$@"\n' "$BUSYBOX" >"$SHIM/awk" && chmod +x "$SHIM/awk"
  else
    ln -s "$a" "$SHIM/awk"
  fi
  PATH="$SHIM:$PATH"
  [ "$(command -v awk)" = "$SHIM/awk" ] || { echo "the awk shim is not first on PATH" >&2; exit 1; }
  name=$(basename "$a")
  check "$name" deb822-only http://deb822.example/debian
  check "$name" list-only http://list.example/debian
  check "$name" both http://both-list.example/debian
  check "$name" deb822-variants http://variants.example/debian
  check "$name" neither ""
  check "$name" deb822-only http://deb822.example/debian-security bookworm-security
  check "$name" list-only http://list.example/debian-security bookworm-security
  check "$name" neither http://security.example/debian-security bookworm-security
  check "$name" list-only "" bookworm-updates
  check "$name" official http://official.example/debian
  check "$name" official http://official.example/debian-security bookworm-security
  check "$name" empty ""
  check "$name" does-not-exist ""
  check_error "$name" neither
  check_error "$name" empty
  PATH=${PATH#"$SHIM:"}
done
echo "debian_mirror: ${#AWKS[@]} awk(s) (${AWKS[*]}), $ERRORS failure(s)"
[ "$ERRORS" -eq 0 ]
