#!/bin/sh
# Copies the endpoint profiles of config/qos/udp.xml into docker/qos/discovery_client.xml
# (everything after each file's "==== Endpoint profiles" comment); the participant part of
# discovery_client.xml is kept. Run after editing udp.xml; ctest uvms_docker_lint_discovery_qos
# fails until the two agree.
set -eu
root=$(cd "$(dirname "$0")/../.." && pwd)
client=$root/docker/qos/discovery_client.xml
udp=$root/config/qos/udp.xml
tmp=$client.tmp
# A comment that starts "==== Endpoint profiles" ends at the first line with "==== -->".
awk '{print} /==== Endpoint profiles/{m=1} m && /==== -->/{exit}' "$client" >"$tmp"
awk 'p{print} /==== Endpoint profiles/{m=1} m && !p && /==== -->/{p=1}' "$udp" >>"$tmp"
mv "$tmp" "$client"
