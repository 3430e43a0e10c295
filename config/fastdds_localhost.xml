<?xml version="1.0" encoding="UTF-8" ?>
<!--
  The project's DDS profile: Fast DDS (rmw_fastrtps_cpp) on this machine only.

  Named by FASTRTPS_DEFAULT_PROFILES_FILE (Jazzy's Fast DDS 2.14 reads that name) wherever the
  project starts processes. ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST alone still binds UDP
  sockets to 0.0.0.0 and to the machine's other addresses; this profile binds 127.0.0.1 only:
  the builtin transports are off, UDPv4 is whitelisted to loopback, shared memory carries
  same-host data, and discovery goes to localhost peers (no multicast).
  Bring your own profile (or ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET without it) to use a network.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>rlp_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- initial peers are tried on the ports of participant ids 0..N-1 (default 4):
             the graph, the CLI and the tests run more participants than that -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>rlp_shm</transport_id>
        <type>SHM</type>
        <!-- a 640x480 rgb8 image is 900 KiB: larger than the default 512 KiB segment it went
             over UDP in fragments (110 msg/s sustained, measured; 415 with 8 MiB). tmpfs
             pages are only used as they are written. -->
        <segment_size>8388608</segment_size>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="rlp_localhost" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>rlp_udp_loopback</transport_id>
          <transport_id>rlp_shm</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <!-- A participant that starts often learns of the others only from their next
               periodic announcement (measured: 10 ms or 2-3 s, at Fast DDS's default
               period of 3 s), too late for a `ros2 topic list` without a daemon. Every
               250 ms costs an idle node 0.4 % of a core instead of 0.1 %. -->
          <discovery_config>
            <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
          </discovery_config>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
