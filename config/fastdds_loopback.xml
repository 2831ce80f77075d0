<?xml version="1.0" encoding="UTF-8" ?>
<!-- A loopback-only Fast DDS profile for the other side of the package's DDS link: a ROS 2 node
     on this host (FASTRTPS_DEFAULT_PROFILES_FILE=this file, RMW_IMPLEMENTATION=rmw_fastrtps_cpp)
     or any Fast DDS tool run by hand. UDPv4 on 127.0.0.1 only, unicast discovery with 127.0.0.1
     as the initial peer (32 participants), no multicast, no builtin transports: the same
     participant the package builds in code (include/hfr_egomotion/dds/participant.h).
     test_dds checks that Fast DDS reads it that way. doc/dds.md. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>hfr_loopback_udp</transport_id>
      <type>UDPv4</type>
      <maxInitialPeersRange>32</maxInitialPeersRange>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="hfr_loopback" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>hfr_loopback_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <defaultUnicastLocatorList>
        <locator>
          <udpv4>
            <address>127.0.0.1</address>
          </udpv4>
        </locator>
      </defaultUnicastLocatorList>
      <builtin>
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
