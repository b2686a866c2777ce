# Demo "two-pairs" (docs/deploy.md, "docker-compose demos"): two leader/follower pairs, each
# pair's two programs in containers of their own, through one channel container that relays
# both pairs, each pair over its own WAN preset (config/profiles/). scripts/compose-demo
# two-pairs runs it and checks each pair against teleop sim; by hand:
#
#   cd deploy && TELEOP_BASE=local/debian:bookworm docker-compose -f docker-compose.two-pairs.yml build
#   TELEOP_START_AT=$(( $(date +%s%N) + 10000000000 )) docker-compose -f docker-compose.two-pairs.yml up
#
# Settings: those of docker-compose.yml (TELEOP_SUBNET default 172.28.1 here; the second
# pair's leader is at .14, its follower at .15), and
#   TELEOP_PAIR0_SETS, TELEOP_PAIR1_SETS  space-separated K=V overrides of one pair, given to
#                    its leader and follower as --set K=V and to the channel as
#                    --pair-set P:K=V (default: the transatlantic preset for pair 0, geo-satellite for pair 1,
#                    the backward path with its own seed)
#   TELEOP_LEADER_TRANSPORT, TELEOP_CHANNEL_TRANSPORT, TELEOP_FOLLOWER_TRANSPORT
#                    as in docker-compose.yml: both leaders on the first, the channel on the
#                    second, both followers on the third (cyclonedds by default)
# The logs: channel.json/.csv in TELEOP_OUT, each pair's leader and follower in
# TELEOP_OUT/pair-0/ and pair-1/ (what `teleop merge DIR --channel-json ... --pair P` reads).
version: "2.4"

x-teleop: &teleop
  image: teleop:latest
  build:
    context: ..
    dockerfile: deploy/docker/Dockerfile
    args:
      BASE: "${TELEOP_BASE:-debian:bookworm}"
  working_dir: /srv/teleop
  user: "${TELEOP_UID:-0}:${TELEOP_GID:-0}"
  init: true
  stop_signal: SIGTERM
  stop_grace_period: 10s
  cap_add: [SYS_NICE, IPC_LOCK]
  cpu_rt_runtime: "${TELEOP_RT_RUNTIME:-150000}us"
  ulimits:
    rtprio: ${TELEOP_RTPRIO:-0}
    memlock: ${TELEOP_MEMLOCK:-8388608}
  environment:
    CYCLONEDDS_URI: file:///etc/teleop/cyclonedds.xml
    TELEOP_SUBNET: "${TELEOP_SUBNET:-172.28.1}"
    TELEOP_CONFIG: "${TELEOP_CONFIG:-config/paper.json}"
    TELEOP_DOMAIN: "${TELEOP_DOMAIN:-7}"
    TELEOP_DURATION: "${TELEOP_DURATION:-}"
    TELEOP_START_AT: "${TELEOP_START_AT:-}"
    TELEOP_START_FILE: "${TELEOP_START_FILE:-}"
    TELEOP_WAIT_START: >-
      if [ -n "$$TELEOP_START_FILE" ]; then
      while [ ! -s "$$TELEOP_START_FILE" ]; do sleep 0.1; done;
      TELEOP_START_AT=$$(cat "$$TELEOP_START_FILE"); fi;
    TELEOP_ARGS: "${TELEOP_ARGS:-}"
    TELEOP_PAIR0_SETS: "${TELEOP_PAIR0_SETS:-delay.forward=@config/profiles/transatlantic.json delay.backward=@config/profiles/transatlantic.json delay.backward.seed=2}"
    TELEOP_LEADER_TRANSPORT: "${TELEOP_LEADER_TRANSPORT:-cyclonedds}"
    TELEOP_CHANNEL_TRANSPORT: "${TELEOP_CHANNEL_TRANSPORT:-cyclonedds}"
    TELEOP_FOLLOWER_TRANSPORT: "${TELEOP_FOLLOWER_TRANSPORT:-cyclonedds}"
    TELEOP_PAIR1_SETS: "${TELEOP_PAIR1_SETS:-delay.forward=@config/profiles/geo-satellite.json delay.backward=@config/profiles/geo-satellite.json delay.backward.seed=2}"
  volumes:
    - ../config:/srv/teleop/config:ro
    - ./docker/cyclonedds.xml:/etc/teleop/cyclonedds.xml:ro
    - ./docker/fastdds-profile.sh:/etc/teleop/fastdds-profile.sh:ro
    - ../scripts/dds-profile:/etc/teleop/dds-profile:ro
    - "${TELEOP_OUT:-../out/docker}:/srv/teleop/out"

# An endpoint of pair P: teleop-<role> ... --pair P --transport T (TELEOP_<ROLE>_TRANSPORT)
#   --set K=V (each of TELEOP_PAIR<P>_SETS) --out out/pair-P. The channel: --pair 0 --pair 1
#   --pair-set P:K=V ... --out out.
x-endpoint: &endpoint >-
  role=$$0; pair=$$1; eval "sets=\$$TELEOP_PAIR$${pair}_SETS"; set --;
  for kv in $$sets; do set -- "$$@" --set "$$kv"; done;
  eval "TELEOP_TRANSPORT=\$$TELEOP_$$(echo "$$role" | tr a-z A-Z)_TRANSPORT";
  . /etc/teleop/fastdds-profile.sh;
  mkdir -p out/pair-$$pair; eval "$$TELEOP_WAIT_START";
  exec teleop-$$role --config "$$TELEOP_CONFIG" --domain "$$TELEOP_DOMAIN" --pair $$pair
  --transport "$$TELEOP_TRANSPORT"
  $${TELEOP_START_AT:+--start-at "$$TELEOP_START_AT"}
  $${TELEOP_DURATION:+--duration "$$TELEOP_DURATION"}
  --out out/pair-$$pair "$$@" $$TELEOP_ARGS

services:
  teleop-channel:
    <<: *teleop
    hostname: teleop-channel
    # The channel relays every pair's samples in both directions: twice an endpoint's budget.
    cpu_rt_runtime: "${TELEOP_CHANNEL_RT_RUNTIME:-300000}us"
    command:
      - sh
      - -c
      - >-
        eval "$$TELEOP_WAIT_START"; set --;
        TELEOP_TRANSPORT=$$TELEOP_CHANNEL_TRANSPORT; . /etc/teleop/fastdds-profile.sh;
        for kv in $$TELEOP_PAIR0_SETS; do set -- "$$@" --pair-set "0:$$kv"; done;
        for kv in $$TELEOP_PAIR1_SETS; do set -- "$$@" --pair-set "1:$$kv"; done;
        exec teleop-channel --config "$$TELEOP_CONFIG" --domain "$$TELEOP_DOMAIN"
        --pair 0 --pair 1 --transport "$$TELEOP_TRANSPORT"
        $${TELEOP_START_AT:+--start-at "$$TELEOP_START_AT"}
        $${TELEOP_DURATION:+--duration "$$TELEOP_DURATION"}
        --out out "$$@" $$TELEOP_ARGS
    networks:
      teleop:
        ipv4_address: "${TELEOP_SUBNET:-172.28.1}.12"

  teleop-leader:
    <<: *teleop
    hostname: teleop-leader
    command: [sh, -c, *endpoint, leader, "0"]
    networks:
      teleop:
        ipv4_address: "${TELEOP_SUBNET:-172.28.1}.11"

  teleop-follower:
    <<: *teleop
    hostname: teleop-follower
    command: [sh, -c, *endpoint, follower, "0"]
    networks:
      teleop:
        ipv4_address: "${TELEOP_SUBNET:-172.28.1}.13"

  teleop-leader-1:
    <<: *teleop
    hostname: teleop-leader-1
    command: [sh, -c, *endpoint, leader, "1"]
    networks:
      teleop:
        ipv4_address: "${TELEOP_SUBNET:-172.28.1}.14"

  teleop-follower-1:
    <<: *teleop
    hostname: teleop-follower-1
    command: [sh, -c, *endpoint, follower, "1"]
    networks:
      teleop:
        ipv4_address: "${TELEOP_SUBNET:-172.28.1}.15"

networks:
  teleop:
    driver: bridge
    ipam:
      config:
        - subnet: "${TELEOP_SUBNET:-172.28.1}.0/24"
