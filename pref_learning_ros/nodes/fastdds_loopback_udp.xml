<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile of the pref_learning_ros nodes (nodes/transport.py): what rmw_fastrtps does
  for ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, without the shared-memory transport.
  UDPv4 on the loopback interface only, discovery by unicast to 127.0.0.1 for participant ids
  0..31 (as LOCALHOST), no multicast. Set PREF_LEARNING_ROS_SHM=1 to keep rmw's own LOCALHOST
  transports, or FASTRTPS_DEFAULT_PROFILES_FILE to use a profile of your own.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>pref_learning_loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="pref_learning_loopback_udp" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>pref_learning_loopback_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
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
</dds>
