# The teleop programs on Debian 12 (bookworm), for the compose demos of deploy/
# (scripts/compose-demo; docs/deploy.md, "docker-compose demos"). Build context: the
# repository root, e.g.
#   docker build -f deploy/docker/Dockerfile -t teleop:latest .
#   docker build -f deploy/docker/Dockerfile --build-arg BASE=local/debian:bookworm -t teleop:latest .
# BASE: debian:bookworm where Docker Hub is reachable; scripts/compose-demo makes
# local/debian:bookworm with debootstrap where no registry is (the base has to be Debian 12:
# the packages below are bookworm's).
#
# Two stages: `build` has the compilers and the -dev packages and builds the four programs;
# the image that runs has only the runtime libraries and /opt/teleop. Layers are ordered so
# that a change of the sources reinstalls no package: the package layers come first.
ARG BASE=debian:bookworm

# ---- build ----------------------------------------------------------------------------------
FROM ${BASE} AS build
ARG DEBIAN_FRONTEND=noninteractive
# The build packages of TELEOP_PACKAGES in scripts/lib.sh (cyclonedds-tools for idlc; no test,
# benchmark or plotting packages: the image builds neither tests nor benchmarks), with the
# Fast DDS transport (docs/transport.md): libfastrtps-dev, and fastddsgen with the Java
# runtime it runs on (it generates the types at build time; the image that runs has no Java),
# and Debian's rosidl, which turns msg/ into the device boundary's IDL (docs/devices.md, "Types").
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      g++ make cmake pkg-config \
      libeigen3-dev nlohmann-json3-dev libcli11-dev \
      cyclonedds-dev cyclonedds-tools libssl-dev \
      liborocos-kdl-dev libkdl-parser-dev liburdfdom-dev libtinyxml2-dev \
      libzstd-dev libwebsocketpp-dev libasio-dev \
      libfastrtps-dev fastddsgen default-jre-headless \
      rosidl-tools python3-rosidl python3-empy python3-yaml python3-catkin-pkg \
 && rm -rf /var/lib/apt/lists/*

# Only what the build reads (.dockerignore keeps build folders, out/ and .git out of the
# context as well).
WORKDIR /src/teleop
COPY CMakeLists.txt ./
COPY cmake cmake
COPY idl idl
COPY common common
COPY tools tools
COPY leader leader
COPY follower follower
COPY channel channel
COPY device device
COPY fuzz fuzz
COPY msg msg
RUN cmake -S /src/teleop -B /build -DCMAKE_BUILD_TYPE=Release \
      -DTELEOP_BUILD_TESTS=OFF -DTELEOP_BUILD_BENCH=OFF -DTELEOP_WITH_FASTDDS=ON \
 && cmake --build /build -j"$(nproc)" --target teleop teleop-leader teleop-follower teleop-channel \
      teleop-device \
 && mkdir -p /opt/teleop/bin \
 && cp /build/bin/teleop /build/bin/teleop-leader /build/bin/teleop-follower \
       /build/bin/teleop-channel /build/bin/teleop-device /opt/teleop/bin/ \
 && strip /opt/teleop/bin/*

# ---- run ------------------------------------------------------------------------------------
FROM ${BASE}
ARG DEBIAN_FRONTEND=noninteractive
# Runtime libraries only: Cyclone DDS (libddsc0debian, with its security plugins), Fast DDS
# (libfastrtps2.9, which brings libfastcdr1, tinyxml2 and foonathan-memory), libcrypto
# (libssl3: teleop pki and the credential checks), KDL, kdl_parser, urdfdom and tinyxml2
# (URDF arms and their checks, docs/models.md), zstd (MCAP recordings, docs/recording.md),
# and ddsperf (cyclonedds-tools) to measure the DDS path between
# containers. libstdc++ is part of the base.
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libddsc0debian libfastrtps2.9 libfastcdr1 libssl3 \
      liborocos-kdl1.5 libkdl-parser1d liburdfdom-model3.0 libtinyxml2-9 libzstd1 \
      cyclonedds-tools \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /opt/teleop /opt/teleop
# The scenarios and DDS profiles, after the build: a change of config/ recompiles nothing
# (the build reads none of it). The compose demos mount the repository's config/ over the
# working folder's config/ in any case.
COPY config /opt/teleop/config
COPY deploy/docker/cyclonedds.xml /etc/teleop/cyclonedds.xml
COPY deploy/docker/fastdds-profile.sh /etc/teleop/fastdds-profile.sh
COPY scripts/dds-profile /etc/teleop/dds-profile
ENV PATH=/opt/teleop/bin:$PATH \
    CYCLONEDDS_URI=file:///etc/teleop/cyclonedds.xml
WORKDIR /srv/teleop
CMD ["teleop", "--help"]
