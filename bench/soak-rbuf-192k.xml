<?xml version="1.0" encoding="UTF-8"?>
<!-- bench/soak.sh's second deployment (docs/results.md, "Memory over a long run"):
     config/dds/loopback.xml with Cyclone's receive buffer (Sizing/ReceiveBufferSize, 1 MiB
     by default, one per receive thread) at 192 KiB. The resident memory the receive
     buffers add as Cyclone's receive thread moves through them then stops growing within
     about 10 minutes, instead of a sawtooth of about 0.9 MB every 27 minutes. -->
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
    <Sizing>
      <ReceiveBufferSize>192KiB</ReceiveBufferSize>
    </Sizing>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
