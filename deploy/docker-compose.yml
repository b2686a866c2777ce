# Demo "paper" (docs/deploy.md, "docker-compose demos"): the paper scenario with the three
# programs in three containers, as on three machines. scripts/compose-demo paper builds the
# image, runs it, collects and checks the results; by hand (Debian's docker-compose 1.29 and
# docker.io, /usr/bin first on PATH):
#
#   cd deploy && TELEOP_BASE=local/debian:bookworm docker-compose build
#   TELEOP_START_AT=$(( $(date +%s%N) + 10000000000 )) docker-compose up
#   docker-compose ps        # each service's exit code; then docker-compose down
#
# (`up --abort-on-container-exit` would stop the channel when the leader exits, before the
# channel has written its summary: run `up` and read the exit codes.)
#
# Settings (environment variables of the `docker-compose` command, all optional):
#   TELEOP_BASE      base image of deploy/docker/Dockerfile (default debian:bookworm)
#   TELEOP_SUBNET    first three numbers of the demo's /24 (default 172.28.0): the network
#                    this file creates; the programs are at .11 (leader), .12 (channel),
#                    .13 (follower), the peers of deploy/docker/cyclonedds.xml
#   TELEOP_CONFIG    scenario inside the containers   (default config/paper.json, relative to the
#                    containers' working folder: this repository's config/, mounted
#                    read-only)
#   TELEOP_DOMAIN    DDS domain id                    (default 7)
#   TELEOP_DURATION  run time in s                    (default: the scenario's)
#   TELEOP_START_AT  CLOCK_REALTIME epoch ns of t = 0, the same for the three programs
#                    (the containers share the host's clock); default: each program
#                    starts when its DDS peers are matched
#   TELEOP_ARGS      more options for all three, e.g.
#                    "--set delay.forward=@config/profiles/lte.json"
#   TELEOP_SECURITY  --security folder inside the containers (docker-compose.secure.yml sets it)
#   TELEOP_LEADER_TRANSPORT, TELEOP_CHANNEL_TRANSPORT, TELEOP_FOLLOWER_TRANSPORT
#                    each program's --transport, cyclonedds (default) or fastdds (demo
#                    "mixed": fastdds, cyclonedds, fastdds); a program on fastdds reads
#                    config/dds/fastdds-lan.xml filled in with the fixed addresses below
#                    (deploy/docker/fastdds-profile.sh). With TELEOP_SECURITY all three on
#                    one vendor (the programs refuse a secure mix, docs/security.md).
#   TELEOP_OUT       host folder for the logs         (default ../out/docker)
#   TELEOP_UID, TELEOP_GID  owner of the log files    (default 0:0, root)
#   Real time: TELEOP_RT_RUNTIME, TELEOP_CHANNEL_RT_RUNTIME  SCHED_FIFO budget of each
#                    endpoint's and of the channel's container in µs per 1 s (default 150000
#                    and 300000; the sum must fit the daemon's --cpu-rt-runtime, 0 = none:
#                    the programs then run without SCHED_FIFO and say so in <role>.json
#                    "realtime"). A container whose real-time threads use up their budget is
#                    throttled for the rest of the second: too small a budget shows as
#                    release errors of hundreds of ms and watchdog safe-holds.
#              TELEOP_MEMLOCK, TELEOP_RTPRIO  RLIMIT_MEMLOCK (bytes) and RLIMIT_RTPRIO of the
#                    containers (default 8388608 and 0, the hard limits of the machines this
#                    was written on: a container cannot get more than the daemon's hard limit
#                    without CAP_SYS_RESOURCE, and runc refuses to start it; the programs run
#                    as root with CAP_SYS_NICE and CAP_IPC_LOCK, which need neither limit)
version: "2.4"

x-teleop: &teleop
  image: teleop:latest
  build:
    context: ..
    dockerfile: deploy/docker/Dockerfile
    args:
      BASE: "${TELEOP_BASE:-debian:bookworm}"
  # The containers' working folder: config/ and out/ below are relative to it.
  working_dir: /srv/teleop
  user: "${TELEOP_UID:-0}:${TELEOP_GID:-0}"
  init: true            # SIGTERM from `docker-compose stop` reaches the program
  stop_signal: SIGTERM  # the programs finish the tick, flush the logs, exit 0
  stop_grace_period: 10s
  # Real time where the host allows it: SCHED_FIFO (CAP_SYS_NICE and an RT budget of the
  # container's cgroup), memory locking (CAP_IPC_LOCK, which mlockall needs beyond
  # RLIMIT_MEMLOCK). Each program's <role>.json says what it obtained ("realtime").
  cap_add: [SYS_NICE, IPC_LOCK]
  cpu_rt_runtime: "${TELEOP_RT_RUNTIME:-150000}us"
  ulimits:
    rtprio: ${TELEOP_RTPRIO:-0}
    memlock: ${TELEOP_MEMLOCK:-8388608}
  environment: &teleop-env
    CYCLONEDDS_URI: file:///etc/teleop/cyclonedds.xml
    TELEOP_SUBNET: "${TELEOP_SUBNET:-172.28.0}"
    TELEOP_CONFIG: "${TELEOP_CONFIG:-config/paper.json}"
    TELEOP_DOMAIN: "${TELEOP_DOMAIN:-7}"
    TELEOP_DURATION: "${TELEOP_DURATION:-}"
    TELEOP_START_AT: "${TELEOP_START_AT:-}"
    TELEOP_START_FILE: "${TELEOP_START_FILE:-}"
    # With TELEOP_START_FILE: wait until that file (in out/) holds the start time, then use
    # it as --start-at (scripts/compose-demo writes it once every container runs, so that
    # creating the containers does not eat into the programs' lead).
    TELEOP_WAIT_START: >-
      if [ -n "$$TELEOP_START_FILE" ]; then
      while [ ! -s "$$TELEOP_START_FILE" ]; do sleep 0.1; done;
      TELEOP_START_AT=$$(cat "$$TELEOP_START_FILE"); fi;
    TELEOP_ARGS: "${TELEOP_ARGS:-}"
    TELEOP_SECURITY: "${TELEOP_SECURITY:-}"
    # Each program's DDS implementation (docs/transport.md), cyclonedds or fastdds, in any mix.
    TELEOP_LEADER_TRANSPORT: "${TELEOP_LEADER_TRANSPORT:-cyclonedds}"
    TELEOP_CHANNEL_TRANSPORT: "${TELEOP_CHANNEL_TRANSPORT:-cyclonedds}"
    TELEOP_FOLLOWER_TRANSPORT: "${TELEOP_FOLLOWER_TRANSPORT:-cyclonedds}"
  volumes:
    - ../config:/srv/teleop/config:ro
    - ./docker/cyclonedds.xml:/etc/teleop/cyclonedds.xml:ro
    # For a program on fastdds: its Fast DDS profile, made at start (the file says how).
    - ./docker/fastdds-profile.sh:/etc/teleop/fastdds-profile.sh:ro
    - ../scripts/dds-profile:/etc/teleop/dds-profile:ro
    - "${TELEOP_OUT:-../out/docker}:/srv/teleop/out"

# teleop-<role> --config FILE [--set K=V]... --domain N [--pair ID] [--transport T]
#               [--start-at EPOCH_NS] [--duration S] [--security DIR] --out DIR
#               ($$ is a literal $ for the shell)
services:
  teleop-leader:
    <<: *teleop
    hostname: teleop-leader
    command:
      - sh
      - -c
      - >-
        eval "$$TELEOP_WAIT_START";
        TELEOP_TRANSPORT=$$TELEOP_LEADER_TRANSPORT; . /etc/teleop/fastdds-profile.sh;
        exec teleop-leader --config "$$TELEOP_CONFIG" --domain "$$TELEOP_DOMAIN" --pair 0
        --transport "$$TELEOP_TRANSPORT"
        $${TELEOP_START_AT:+--start-at "$$TELEOP_START_AT"}
        $${TELEOP_DURATION:+--duration "$$TELEOP_DURATION"}
        $${TELEOP_SECURITY:+--security "$$TELEOP_SECURITY"}
        --out out $$TELEOP_ARGS
    networks:
      teleop:
        ipv4_address: "${TELEOP_SUBNET:-172.28.0}.11"

  teleop-channel:
    <<: *teleop
    hostname: teleop-channel
    # The channel relays every pair's samples in both directions: twice an endpoint's budget.
    cpu_rt_runtime: "${TELEOP_CHANNEL_RT_RUNTIME:-300000}us"
    command:
      - sh
      - -c
      - >-
        eval "$$TELEOP_WAIT_START";
        TELEOP_TRANSPORT=$$TELEOP_CHANNEL_TRANSPORT; . /etc/teleop/fastdds-profile.sh;
        exec teleop-channel --config "$$TELEOP_CONFIG" --domain "$$TELEOP_DOMAIN" --pair 0
        --transport "$$TELEOP_TRANSPORT"
        $${TELEOP_START_AT:+--start-at "$$TELEOP_START_AT"}
        $${TELEOP_DURATION:+--duration "$$TELEOP_DURATION"}
        $${TELEOP_SECURITY:+--security "$$TELEOP_SECURITY"}
        --out out $$TELEOP_ARGS
    networks:
      teleop:
        ipv4_address: "${TELEOP_SUBNET:-172.28.0}.12"

  teleop-follower:
    <<: *teleop
    hostname: teleop-follower
    command:
      - sh
      - -c
      - >-
        eval "$$TELEOP_WAIT_START";
        TELEOP_TRANSPORT=$$TELEOP_FOLLOWER_TRANSPORT; . /etc/teleop/fastdds-profile.sh;
        exec teleop-follower --config "$$TELEOP_CONFIG" --domain "$$TELEOP_DOMAIN" --pair 0
        --transport "$$TELEOP_TRANSPORT"
        $${TELEOP_START_AT:+--start-at "$$TELEOP_START_AT"}
        $${TELEOP_DURATION:+--duration "$$TELEOP_DURATION"}
        $${TELEOP_SECURITY:+--security "$$TELEOP_SECURITY"}
        --out out $$TELEOP_ARGS
    networks:
      teleop:
        ipv4_address: "${TELEOP_SUBNET:-172.28.0}.13"

networks:
  teleop:
    driver: bridge
    ipam:
      config:
        - subnet: "${TELEOP_SUBNET:-172.28.0}.0/24"
