<?xml version="1.0" encoding="UTF-8" ?>
<!-- Transport choice "udp", loaded with endpoints.xml: UDPv4 only, for services in
     containers whose IPC namespaces differ (shared memory would be announced but
     unreachable). docs/qos.md. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>uvms_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="uvms.participant" is_default_profile="true">
      <rtps>
        <name>uvms</name>
        <userTransports>
          <transport_id>uvms_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
