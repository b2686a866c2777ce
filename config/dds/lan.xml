<?xml version="1.0" encoding="UTF-8"?>
<!-- Template for running the three programs on separate machines (docs/system.md,
     "DDS configuration"). Copy it per machine and replace:
       IFACE        the network interface that faces the other machines (e.g. eth0, enp3s0)
       LEADER_IP, CHANNEL_IP, FOLLOWER_IP   the three machines' addresses on that network
     Discovery is unicast to the listed peers (no multicast needed on the switch); every
     machine lists all three. Point CYCLONEDDS_URI at the copy:
       export CYCLONEDDS_URI=file:///path/to/lan.xml
     Not used by any test here: tests and `teleop run` use loopback.xml only. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="IFACE"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="LEADER_IP"/>
        <Peer address="CHANNEL_IP"/>
        <Peer address="FOLLOWER_IP"/>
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
