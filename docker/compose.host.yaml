# Override for several machines (docs/deploy.md): host networking, so participants on
# other machines reach each container's RTPS ports directly (a bridge network's NAT hides
# them). Use with the same UVMS_DOMAIN_ID on every machine:
#   docker compose -f docker/compose.yaml -f docker/compose.host.yaml up plant mpc ...
# Shared memory stays off (UVMS_QOS=udp): host networking does not share /dev/shm.
# With a discovery server, the name `discovery` does not resolve on the host network:
# mount a copy of config/qos/discovery_client.xml that names the server's IP and point
# UVMS_QOS_FILES at it (docs/deploy.md).
services:
  plant:
    network_mode: host
  reference:
    network_mode: host
  disturbance:
    network_mode: host
  mpc:
    network_mode: host
  fuzzy:
    network_mode: host
  supervisor:
    network_mode: host
  tools:
    network_mode: host
  discovery:
    network_mode: host
