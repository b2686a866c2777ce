<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS on loopback only: every test, script and the default `teleop run` use it,
     each on a domain id of its own (docs/system.md, "DDS configuration"). No multicast; the
     peer list makes discovery unicast to 127.0.0.1; participant indices are automatic
     with room for many processes on one machine. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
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
