# The Docker engine for scripts/compose-demo and scripts/fresh-check (docs/deploy.md,
# "docker-compose demos"): Debian's packages, a daemon (reused, or started and later stopped),
# and the local base image. Sourced, not executed. The caller defines step MESSAGE (progress),
# fail MESSAGE (exit 1) and cannot_run MESSAGE (exit 77).

# Debian's docker CLI and compose: another docker may come first on PATH, and compose 1.29
# calls whatever `docker` it finds for `docker build`.
export PATH="/usr/bin:/usr/sbin:/bin:/sbin:$PATH"
DOCKER=/usr/bin/docker
COMPOSE=/usr/bin/docker-compose

# docker_tools: installs docker.io, docker-compose and debootstrap where missing (root or
# sudo; else cannot_run). Needs scripts/lib.sh's teleop_install.
docker_tools() {
  local missing=() p
  for p in docker.io docker-compose debootstrap; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -ne 0 ] && ! sudo -n true 2>/dev/null; then
    cannot_run "${missing[*]} missing, and not root (apt-get install -y ${missing[*]})"
  fi
  teleop_install "${missing[@]}" || fail "apt-get install ${missing[*]} failed"
}

# The real-time budget a running dockerd hands out (its --cpu-rt-runtime), 0 without.
docker_daemon_rt_budget() {
  local pid
  pid=$(cat /var/run/docker.pid 2>/dev/null) || { echo 0; return; }
  tr '\0' '\n' <"/proc/$pid/cmdline" 2>/dev/null |
    awk -F= '/^--cpu-rt-runtime=/ { print $2; f = 1 } END { if (!f) print 0 }'
}

# docker_daemon_up LOGDIR BUDGET_US: a daemon answering on /var/run/docker.sock. One that
# runs is reused (also one of another network namespace: the socket is a file); otherwise
# dockerd is started (root) with --cpu-rt-runtime BUDGET_US (less if the kernel's
# real-time bandwidth is smaller; none without RT group scheduling) and its default bridge
# on a subnet named here (TELEOP_DOCKER_BIP, 172.28.254.1/24). Sets DOCKER_RT_BUDGET and
# DOCKER_STARTED_PID (empty when reused): the caller stops that one (docker_daemon_stop).
docker_daemon_up() {
  local log=$1/dockerd.log budget=$2 kernel_rt flags=()
  DOCKER_STARTED_PID=""
  exec 9>/tmp/teleop-dockerd.lock
  flock 9  # one script at a time decides whether to start a daemon
  if "$DOCKER" info >/dev/null 2>&1; then
    DOCKER_RT_BUDGET=$(docker_daemon_rt_budget)
    step "dockerd: one is running, reused (real-time budget ${DOCKER_RT_BUDGET} µs per s)"
  elif pgrep -x dockerd >/dev/null; then
    step "dockerd: running but not answering yet; waiting up to 30 s"
    for _ in $(seq 1 60); do "$DOCKER" info >/dev/null 2>&1 && break; sleep 0.5; done
    "$DOCKER" info >/dev/null 2>&1 || fail "a dockerd runs but does not answer on /var/run/docker.sock"
    DOCKER_RT_BUDGET=$(docker_daemon_rt_budget)
  else
    [ "$(id -u)" -eq 0 ] || cannot_run "no Docker daemon runs, and starting one needs root"
    docker_cgroups_visible || { flock -u 9; cannot_run "no cgroup hierarchy under /sys/fs/cgroup for dockerd"; }
    # cgroup v1's cpu.rt_runtime_us: the kernel schedules real-time tasks per cgroup.
    kernel_rt=$(cat /sys/fs/cgroup/cpu/cpu.rt_runtime_us 2>/dev/null || echo 0)
    [ "$kernel_rt" -gt 50000 ] || budget=0
    [ "$budget" -le $((kernel_rt - 50000)) ] || budget=$((kernel_rt - 50000))
    [ "$budget" -gt 0 ] && flags+=(--cpu-rt-runtime="$budget")
    flags+=(--bip "${TELEOP_DOCKER_BIP:-172.28.254.1/24}")
    step "dockerd: starting one (${flags[*]}), log $log"
    /usr/sbin/dockerd "${flags[@]}" >"$log" 2>&1 &
    DOCKER_STARTED_PID=$!
    for _ in $(seq 1 150); do
      "$DOCKER" info >/dev/null 2>&1 && break
      kill -0 "$DOCKER_STARTED_PID" 2>/dev/null || break
      sleep 0.2
    done
    if ! "$DOCKER" info >/dev/null 2>&1; then
      tail -5 "$log" >&2
      kill "$DOCKER_STARTED_PID" 2>/dev/null
      DOCKER_STARTED_PID=""
      flock -u 9
      cannot_run "dockerd did not start (log: $log)"
    fi
    DOCKER_RT_BUDGET=$budget
  fi
  flock -u 9
}

# `ip netns exec` gives its command a mount namespace with a sysfs of the network namespace,
# without the cgroup hierarchies that dockerd needs: mount them again there (cgroup v1, the
# hierarchies this kernel has, as /proc/cgroups lists them; only in this mount namespace).
docker_cgroups_visible() {
  [ -e /sys/fs/cgroup/devices ] || [ -e /sys/fs/cgroup/cgroup.controllers ] && return 0
  grep -q " /sys sysfs " /proc/self/mounts || return 1
  step "dockerd: /sys/fs/cgroup is empty here (ip netns exec): mounting the cgroup hierarchies in this mount namespace"
  mount -t tmpfs -o mode=755 cgroup /sys/fs/cgroup || return 1
  local c
  for c in $(awk '!/^#/ && $4 == 1 { print $1 }' /proc/cgroups); do
    mkdir -p "/sys/fs/cgroup/$c" && mount -t cgroup -o "$c" cgroup "/sys/fs/cgroup/$c" 2>/dev/null ||
      rmdir "/sys/fs/cgroup/$c" 2>/dev/null
  done
  mkdir -p /sys/fs/cgroup/systemd && mount -t cgroup -o none,name=systemd cgroup /sys/fs/cgroup/systemd 2>/dev/null
  [ -e /sys/fs/cgroup/devices ]
}

# docker_daemon_stop PID: stops the dockerd this script started (SIGTERM, 15 s, SIGKILL).
docker_daemon_stop() {
  [ -n "$1" ] || return 0
  echo "== stopping the dockerd this script started (pid $1)"
  kill -TERM "$1" 2>/dev/null
  for _ in $(seq 1 150); do kill -0 "$1" 2>/dev/null || return 0; sleep 0.1; done
  kill -KILL "$1" 2>/dev/null
}

# debian_mirror [APT_DIR] [SUITE]: the Debian mirror apt uses for SUITE (default bookworm; for
# debootstrap), from
# APT_DIR (default /etc/apt): sources.list and sources.list.d/*.list (one-line "deb [OPTIONS]
# URI SUITE COMPONENTS..." entries) and sources.list.d/*.sources (deb822 stanzas: Types with
# deb, URIs, Suites; Enabled: no skipped; field names in any case), the first entry whose
# suite is exactly SUITE, its first URI. Only files that exist are read: mawk (Debian's
# awk) stops at the first one that does not, and official Debian 12 images have no
# sources.list, only sources.list.d/debian.sources. POSIX awk (no gawk extension). Prints
# nothing and returns 1 when there is none.
debian_mirror() {
  local dir=${1:-/etc/apt} suite=${2:-bookworm} files=() f
  for f in "$dir/sources.list" "$dir"/sources.list.d/*.list "$dir"/sources.list.d/*.sources; do
    [ -f "$f" ] && [ -r "$f" ] && files+=("$f")
  done
  [ ${#files[@]} -gt 0 ] || return 1
  awk -v suite="$suite" '
    function flush() {
      if (deb822 && types ~ /(^| )deb( |$)/ && enabled != "no" && uri != "" && uri !~ /^cdrom:/ &&
          index(" " suites " ", " " suite " ")) { print uri; found = 1; exit }
      types = ""; uri = ""; suites = ""; enabled = ""
    }
    function value(line) { sub(/^[^:]*:[ \t]*/, "", line); gsub(/[ \t]+/, " ", line); sub(/ $/, "", line); return line }
    FNR == 1 { flush(); deb822 = FILENAME ~ /\.sources$/ }
    { sub(/\r$/, "") }
    /^[ \t]*#/ { next }
    !deb822 && $1 == "deb" {
      i = 2
      if ($i ~ /^\[/) { while (i <= NF && $i !~ /\]$/) i++; i++ }
      if ($(i + 1) == suite && $i !~ /^cdrom:/) { print $i; found = 1; exit }
      next
    }
    !deb822 { next }
    /^[ \t]*$/ { flush(); next }
    /^[ \t]/ { next }  # a continuation line (e.g. of an inline Signed-By key)
    { key = $0; sub(/:.*/, "", key); key = tolower(key) }
    key == "types" { types = value($0) }
    key == "uris" { uri = value($0); sub(/ .*/, "", uri) }
    key == "suites" { suites = value($0) }
    key == "enabled" { enabled = tolower(value($0)) }
    END { if (!found) flush(); exit !found }
  ' "${files[@]}"
}

# bootstrap_mirror [APT_DIR]: the mirror debootstrap uses: TELEOP_DEBIAN_MIRROR if set, else
# debian_mirror's; fail (saying what was looked for) when there is none.
bootstrap_mirror() {
  local dir=${1:-/etc/apt}
  [ -n "${TELEOP_DEBIAN_MIRROR:-}" ] && { echo "$TELEOP_DEBIAN_MIRROR"; return 0; }
  debian_mirror "$dir" && return 0
  fail "no bookworm mirror found in $dir: neither a 'deb URI bookworm ...' line in sources.list or sources.list.d/*.list nor an enabled deb stanza with 'Suites: bookworm' in sources.list.d/*.sources; set TELEOP_DEBIAN_MIRROR=URI (e.g. http://deb.debian.org/debian)"
}

# official_apt_sources MIRROR [SECURITY_MIRROR]: the deb822 sources.list.d/debian.sources of
# the official Debian 12 image (which has no sources.list), on MIRROR; the bookworm-security
# stanza only with SECURITY_MIRROR.
official_apt_sources() {
  printf 'Types: deb\nURIs: %s\nSuites: bookworm bookworm-updates\nComponents: main\nSigned-By: %s\n' \
    "$1" /usr/share/keyrings/debian-archive-keyring.gpg
  [ -n "${2:-}" ] || return 0
  printf '\nTypes: deb\nURIs: %s\nSuites: bookworm-security\nComponents: main\nSigned-By: %s\n' \
    "$2" /usr/share/keyrings/debian-archive-keyring.gpg
}

# docker_base_image IMAGE LOGDIR: IMAGE present; local/debian:bookworm is made here from a
# rootfs tarball kept in TELEOP_CACHE (default ~/.cache/teleop), made by debootstrap
# --variant=minbase from the mirror apt uses if missing; another name is left to docker
# build to pull.
docker_base_image() {
  local base=$1 cache tarball mirror rootfs
  if "$DOCKER" image inspect "$base" >/dev/null 2>&1; then
    step "base image $base: present"
    return 0
  fi
  if [ "$base" != local/debian:bookworm ]; then
    step "base image $base: not present; docker build will pull it"
    return 0
  fi
  cache=${TELEOP_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/teleop}
  tarball=$cache/debian-bookworm-minbase.tar
  mkdir -p "$cache" || fail "cannot create the cache folder $cache"
  if [ ! -s "$tarball" ]; then
    mirror=$(bootstrap_mirror /etc/apt) || exit 1
    rootfs=$(mktemp -d "$cache/rootfs.XXXXXX")
    step "base image: debootstrap --variant=minbase bookworm from $mirror (minutes on a busy machine)"
    debootstrap --variant=minbase bookworm "$rootfs" "$mirror" >"$2/debootstrap.log" 2>&1 ||
      { tail -5 "$2/debootstrap.log"; rm -rf "$rootfs"; fail "debootstrap failed"; }
    if ! tar --numeric-owner -C "$rootfs" -cf "$tarball.tmp" . || ! mv "$tarball.tmp" "$tarball"; then
      rm -rf "$rootfs" "$tarball.tmp"
      fail "tar of the rootfs failed"
    fi
    rm -rf "$rootfs"
  fi
  step "base image: docker import $tarball as $base"
  "$DOCKER" import "$tarball" "$base" >/dev/null || fail "docker import failed"
}
