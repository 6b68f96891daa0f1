<?xml version="1.0" encoding="UTF-8" ?>
<!-- Transport choice "discovery_client", loaded with endpoints.xml: UDPv4 only (shared
     memory does not cross container IPC namespaces), discovery through a Fast DDS discovery
     server instead of multicast SPDP (the compose profile `discovery`, networks without
     multicast). Server: `fastdds discovery -i 0 -l 0.0.0.0 -p 11811` on the host name
     `discovery` (the compose service; Fast DDS resolves a locator address that is not an IP
     by DNS). Fast DDS 2.9 does not expand environment variables in XML, so another server
     address means another copy of this small file (docs/deploy.md). The prefix is the one
     `fastdds discovery -i 0` announces (server id 0). With a discovery server the domain
     id no longer separates systems: one server per system. -->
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
        <builtin>
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>discovery</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>uvms_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
