<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS for the docker-compose demo (deploy/docker-compose.yml, docs/deploy.md).
     Each container has one interface, eth0, on the compose network 172.28.0.0/24.
     Discovery is unicast to the three static addresses of the compose file (multicast
     off, as on most real networks between machines): one program per container, so
     participant index 0 in each; the automatic index leaves room for a `ddsperf` or
     a second program per container. Keep the peers in step with the ipv4_address
     values of docker-compose.yml (tests/test_deploy.cpp checks they agree). -->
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
        <Peer address="172.28.0.11"/>  <!-- teleop-leader -->
        <Peer address="172.28.0.12"/>  <!-- teleop-channel -->
        <Peer address="172.28.0.13"/>  <!-- teleop-follower -->
      </Peers>
    </Discovery>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
