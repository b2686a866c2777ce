# The teleop programs on Debian 12 (bookworm), for deploy/docker-compose.yml.
# Build context: the repository root (the compose file sets it), e.g.
#   docker build -f deploy/docker/Dockerfile -t teleop:latest .
# Not built here: this machine has no Docker engine (docs/deploy.md says what was run).
FROM debian:bookworm

ARG DEBIAN_FRONTEND=noninteractive
# The project's Debian packages, as TELEOP_PACKAGES in scripts/lib.sh (without
# docker-compose, which only the host's test of this file needs).
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      build-essential cmake pkg-config \
      libeigen3-dev nlohmann-json3-dev libcli11-dev \
      libgtest-dev libbenchmark-dev \
      cyclonedds-dev cyclonedds-tools \
      libssl-dev openssl \
      gnuplot-nox python3 \
      liborocos-kdl-dev libkdl-parser-dev liburdfdom-dev \
 && rm -rf /var/lib/apt/lists/*

# Only what the build reads: a build folder of the host never enters the image.
WORKDIR /src/teleop
COPY CMakeLists.txt ./
COPY idl idl
COPY common common
COPY tools tools
COPY leader leader
COPY follower follower
COPY channel channel
COPY config config

# Build with cmake into /opt/teleop: the programs in /opt/teleop/bin, the scenarios and
# DDS configs in /opt/teleop/config (the compose file mounts the host's config/ over
# config/ of the working folder /srv/teleop, so edits there need no rebuild).
RUN cmake -S /src/teleop -B /opt/teleop/build -DCMAKE_BUILD_TYPE=Release \
      -DTELEOP_BUILD_TESTS=OFF -DTELEOP_BUILD_BENCH=OFF \
 && cmake --build /opt/teleop/build -j"$(nproc)" \
 && mkdir -p /opt/teleop/bin \
 && cp /opt/teleop/build/bin/teleop /opt/teleop/build/bin/teleop-leader \
       /opt/teleop/build/bin/teleop-follower /opt/teleop/build/bin/teleop-channel \
       /opt/teleop/bin/ \
 && cp -r /src/teleop/config /opt/teleop/config

COPY deploy/docker/cyclonedds.xml /etc/teleop/cyclonedds.xml
ENV PATH=/opt/teleop/bin:$PATH \
    CYCLONEDDS_URI=file:///etc/teleop/cyclonedds.xml
WORKDIR /srv/teleop
CMD ["teleop", "--help"]
