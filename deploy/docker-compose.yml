# docker-compose demo: the three programs in three containers, as on three machines
# (issue 4; docs/deploy.md, "docker-compose"). Validated with `docker-compose config`
# only (tests/test_deploy.cpp); it has not been run here, where there is no Docker
# engine.
#
#   cd deploy && docker-compose build && docker-compose up
#
# Settings (environment variables of the `docker-compose` command, all optional):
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
#   TELEOP_OUT       host folder for the logs         (default ../out/docker)
#   TELEOP_UID, TELEOP_GID  owner of the log files    (default 0:0, root)
version: "3.8"

x-teleop: &teleop
  image: teleop:latest
  build:
    context: ..
    dockerfile: deploy/docker/Dockerfile
  # The containers' working folder: config/ and out/ below are relative to it.
  working_dir: /srv/teleop
  user: "${TELEOP_UID:-0}:${TELEOP_GID:-0}"
  init: true            # SIGTERM from `docker-compose stop` reaches the program
  stop_signal: SIGTERM  # the programs finish the tick, flush the logs, exit 0
  stop_grace_period: 10s
  environment:
    CYCLONEDDS_URI: file:///etc/teleop/cyclonedds.xml
    TELEOP_CONFIG: "${TELEOP_CONFIG:-config/paper.json}"
    TELEOP_DOMAIN: "${TELEOP_DOMAIN:-7}"
    TELEOP_DURATION: "${TELEOP_DURATION:-}"
    TELEOP_START_AT: "${TELEOP_START_AT:-}"
    TELEOP_ARGS: "${TELEOP_ARGS:-}"
  volumes:
    - ../config:/srv/teleop/config:ro
    - ./docker/cyclonedds.xml:/etc/teleop/cyclonedds.xml:ro
    - "${TELEOP_OUT:-../out/docker}:/srv/teleop/out"

# teleop-<role> --config FILE [--set K=V]... --domain N [--pair ID] [--start-at EPOCH_NS]
#               [--duration S] --out DIR       ($$ is a literal $ for the shell)
services:
  teleop-leader:
    <<: *teleop
    hostname: teleop-leader
    command:
      - sh
      - -c
      - >-
        exec teleop-leader --config "$$TELEOP_CONFIG" --domain "$$TELEOP_DOMAIN" --pair 0
        $${TELEOP_START_AT:+--start-at "$$TELEOP_START_AT"}
        $${TELEOP_DURATION:+--duration "$$TELEOP_DURATION"}
        --out out $$TELEOP_ARGS
    networks:
      teleop:
        ipv4_address: 172.28.0.11

  teleop-channel:
    <<: *teleop
    hostname: teleop-channel
    command:
      - sh
      - -c
      - >-
        exec teleop-channel --config "$$TELEOP_CONFIG" --domain "$$TELEOP_DOMAIN" --pair 0
        $${TELEOP_START_AT:+--start-at "$$TELEOP_START_AT"}
        $${TELEOP_DURATION:+--duration "$$TELEOP_DURATION"}
        --out out $$TELEOP_ARGS
    networks:
      teleop:
        ipv4_address: 172.28.0.12

  teleop-follower:
    <<: *teleop
    hostname: teleop-follower
    command:
      - sh
      - -c
      - >-
        exec teleop-follower --config "$$TELEOP_CONFIG" --domain "$$TELEOP_DOMAIN" --pair 0
        $${TELEOP_START_AT:+--start-at "$$TELEOP_START_AT"}
        $${TELEOP_DURATION:+--duration "$$TELEOP_DURATION"}
        --out out $$TELEOP_ARGS
    networks:
      teleop:
        ipv4_address: 172.28.0.13

networks:
  teleop:
    driver: bridge
    ipam:
      config:
        - subnet: 172.28.0.0/24
