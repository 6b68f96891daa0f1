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
        <!-- Sized for a process serving the 256 vehicles an endpoint allows: a receiving
             port queues a descriptor per message until its listener takes it, and a
             writer's buffer stays in its segment until every port released it. With
             Fast DDS's defaults (1 MiB, 512) 64 vehicles in lockstep overflowed both:
             dropped messages, repaired by heartbeats, stalled the loop for seconds
             (docs/performance.md). 4096 = 256 vehicles x 16 messages a step; 4 MiB =
             4096 messages of < 1 KiB. -->
        <segment_size>4194304</segment_size>
        <port_queue_capacity>4096</port_queue_capacity>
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
