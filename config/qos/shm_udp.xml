<?xml version="1.0" encoding="UTF-8" ?>
<!-- Transport choice "shm_udp" (the default), loaded with endpoints.xml: shared memory
     carries the traffic between processes on one host, UDPv4 the rest and discovery
     (multicast SPDP). docs/qos.md. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>uvms_shm</transport_id>
        <type>SHM</type>
        <!-- 1 MiB per participant segment: hundreds of our < 1 KiB samples in flight. -->
        <segment_size>1048576</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>uvms_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="uvms.participant" is_default_profile="true">
      <rtps>
        <name>uvms</name>
        <userTransports>
          <transport_id>uvms_shm</transport_id>
          <transport_id>uvms_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
