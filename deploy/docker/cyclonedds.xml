<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS for the docker-compose demos (deploy/docker-compose*.yml, docs/deploy.md).
     Each container has one interface, eth0, on the demo's own network ${TELEOP_SUBNET}.0/24
     (the compose files name the subnet; scripts/compose-demo chooses it, 172.28.0 by
     default). Cyclone expands ${TELEOP_SUBNET} from the container's environment, which the
     compose files set. Discovery is unicast to the static addresses .11 to .15 of the
     compose files (multicast off, as on most real networks between machines): .11 to .13
     are the paper demo's leader, channel and follower, .14 and .15 the second pair of the
     two-pairs demo (in the paper demo no container has them, and nothing answers there).
     One program per container, so participant index 0 in each; the automatic index leaves
     room for a `ddsperf` beside it. tests/system/test_deploy.cpp checks that every static address
     of the compose files is a peer here. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="eth0"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>9</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="${TELEOP_SUBNET}.11"/>  <!-- teleop-leader (pair 0) -->
        <Peer address="${TELEOP_SUBNET}.12"/>  <!-- teleop-channel -->
        <Peer address="${TELEOP_SUBNET}.13"/>  <!-- teleop-follower (pair 0) -->
        <Peer address="${TELEOP_SUBNET}.14"/>  <!-- teleop-leader-1 (two-pairs demo) -->
        <Peer address="${TELEOP_SUBNET}.15"/>  <!-- teleop-follower-1 (two-pairs demo) -->
      </Peers>
    </Discovery>
    <!-- Cyclone's receive buffer at 192 KiB instead of its 1 MiB default: the resident
         memory its receive threads add as they move through the buffer then stops growing
         within about 10 minutes of a run instead of rising for half an hour (docs/results.md,
         "Memory over a long run"). A state sample is well under 1 KiB. -->
    <Sizing>
      <ReceiveBufferSize>192KiB</ReceiveBufferSize>
    </Sizing>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
