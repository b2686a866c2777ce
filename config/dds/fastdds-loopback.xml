<?xml version="1.0" encoding="UTF-8"?>
<!-- Fast DDS on loopback only, the counterpart of loopback.xml for the option "transport fastdds"
     (docs/transport.md). The programs load this file themselves (TELEOP_FASTDDS_PROFILES, set
     by `teleop run`, scripts/lib.sh and the tests) and create their participant from the
     profile "teleop"; they refuse to start when Fast DDS would also read
     DEFAULT_FASTRTPS_PROFILES.xml or FASTRTPS_DEFAULT_PROFILES_FILE.
     - builtin transports off (no shared memory in /dev/shm, no multicast-only discovery),
       one UDPv4 transport allowed on 127.0.0.1 only;
     - discovery by unicast to the initial peer 127.0.0.1, no multicast locators: this is
       what the Cyclone side (loopback.xml, multicast off) can answer;
     - maxInitialPeersRange 61: the peer 127.0.0.1 is tried at the ports of participant
       indices 0..60, as many as Cyclone's MaxAutoParticipantIndex 60 (the default 4 misses
       the fifth process on the machine);
     - maxMessageSize 65500, as Cyclone's MaxMessageSize.
     The domain id is not here: it is the programs' option "domain". -->
<dds>
  <profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>teleop_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <maxMessageSize>65500</maxMessageSize>
        <maxInitialPeersRange>61</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="teleop">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>teleop_udp_loopback</transport_id>
        </userTransports>
        <defaultUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </defaultUnicastLocatorList>
        <builtin>
          <discovery_config>
            <!-- A Fast DDS participant does not answer a newcomer at once: one that started
                 after the first burst of announcements was found only at the next periodic
                 one (3 s by default), too late for the programs' 1.5-2 s start margin. Twenty
                 announcements 100 ms apart cover the start-up of the other programs, then one
                 a second. -->
            <initialAnnouncements>
              <count>20</count>
              <period><sec>0</sec><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <leaseDuration><sec>10</sec></leaseDuration>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
