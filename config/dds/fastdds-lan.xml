<?xml version="1.0" encoding="UTF-8"?>
<!-- Template for the option "transport fastdds" on separate machines, the counterpart of lan.xml
     (docs/transport.md, docs/deploy.md). Copy it per machine and replace:
       OWN_IP       this machine's address on the network that faces the other machines
       LEADER_IP, CHANNEL_IP, FOLLOWER_IP   the three machines' addresses on that network
     Discovery is unicast to the listed peers (no multicast, like lan.xml), only OWN_IP is
     used and announced. Point TELEOP_FASTDDS_PROFILES at the copy:
       export TELEOP_FASTDDS_PROFILES=/path/to/fastdds-lan.xml
     The programs create their participant from the profile "teleop". maxInitialPeersRange
     21 covers Cyclone's MaxAutoParticipantIndex 20 in lan.xml. Not used by the loopback
     tests; deploy/netns/run.sh writes its own copies of it, and so does each Fast DDS container of the
     compose demos (deploy/docker/fastdds-profile.sh, the addresses .11/.12/.13 of its subnet). -->
<dds>
  <profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>teleop_udp_lan</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>OWN_IP</address>
        </interfaceWhiteList>
        <maxMessageSize>65500</maxMessageSize>
        <maxInitialPeersRange>21</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="teleop">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>teleop_udp_lan</transport_id>
        </userTransports>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>OWN_IP</address></udpv4></locator>
        </defaultUnicastLocatorList>
        <builtin>
          <discovery_config>
            <!-- As fastdds-loopback.xml: announcements often enough at start-up that a
                 participant started later is found within the programs' start margin. -->
            <initialAnnouncements>
              <count>20</count>
              <period><sec>0</sec><nanosec>100000000</nanosec></period>
            </initialAnnouncements>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <leaseDuration><sec>10</sec></leaseDuration>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>OWN_IP</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>LEADER_IP</address></udpv4></locator>
            <locator><udpv4><address>CHANNEL_IP</address></udpv4></locator>
            <locator><udpv4><address>FOLLOWER_IP</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
