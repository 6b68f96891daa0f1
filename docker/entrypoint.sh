#!/bin/sh
# uvms-entrypoint: the container's entry point, also usable outside a container (e.g. from
# a network-namespace test): UVMS_BIN_DIR and UVMS_CONFIG_DIR point at a build tree.
#
#   uvms-entrypoint SERVICE [ARGS...]   run SERVICE with the defaults below, ARGS passed on
#   uvms-entrypoint health SERVICE      exit 0 if SERVICE's process is running (healthcheck)
#   uvms-entrypoint --services          print the service names, one a line
#
# SERVICE: plant reference disturbance mpc fuzzy supervisor (the DDS services), uvmsctl,
# launch, sim (the in-process simulator), discovery (a Fast DDS discovery server).
#
# Environment (defaults in brackets):
#   UVMS_BIN_DIR     [/usr/local/bin]              where the product's executables are
#   UVMS_CONFIG_DIR  [/usr/local/share/uvms/config] scenario files and qos/
#   UVMS_QOS         [udp]  the transport choice loaded with qos/endpoints.xml, exported as
#                    UVMS_QOS_FILES (what the services read): udp: qos/udp.xml (UDP only;
#                    shared memory does not cross container IPC namespaces); default:
#                    qos/shm_udp.xml (SHM+UDP); discovery: qos/discovery_client.xml (UDP,
#                    Fast DDS discovery server; the server itself, SERVICE discovery, gets
#                    qos/udp.xml). An explicit UVMS_QOS_FILES wins over UVMS_QOS.
#   UVMS_DOMAIN_ID   [0]    DDS domain id 0..232, exported as UVMS_DDS_DOMAIN (what the
#                    services read); an explicit UVMS_DDS_DOMAIN wins.
#   UVMS_SCENARIO    [$UVMS_CONFIG_DIR/paper.json]  -> --scenario, DDS services and sim
#   UVMS_OUT         [/var/lib/uvms/out]            -> --out, DDS services; sim: $UVMS_OUT/paper
#   UVMS_VEHICLE_ID, UVMS_CLOCK  (unset: not passed) -> --vehicle-id, --clock
#   UVMS_LOG_LEVEL   read by the services themselves (exported unchanged)
#   UVMS_DISCOVERY_HOST [discovery], UVMS_DISCOVERY_PORT [11811], UVMS_DISCOVERY_ID [0]
#   UVMS_DISCOVERY_WAIT [30]  seconds to wait for UVMS_DISCOVERY_HOST to resolve (UVMS_QOS=
#                    discovery: Fast DDS rejects the whole XML file when the name does not)
#   UVMS_ENTRYPOINT_DRY_RUN=1  print the environment and command instead of running it
# An option already among ARGS is not added again. Exit 2: bad service name or setting.
set -eu

UVMS_BIN_DIR=${UVMS_BIN_DIR:-/usr/local/bin}
UVMS_CONFIG_DIR=${UVMS_CONFIG_DIR:-/usr/local/share/uvms/config}
SERVICES="plant reference disturbance mpc fuzzy supervisor uvmsctl launch sim discovery"

die() {  # one line on stderr, then exit with $1
  code=$1
  shift
  printf 'uvms-entrypoint: %s\n' "$*" >&2
  exit "$code"
}

# Executable run for a service; "fastdds" is Debian's fastdds-tools (on PATH), the rest
# are the product's targets in $UVMS_BIN_DIR.
executable_of() {
  case $1 in
    plant | reference | disturbance | mpc | fuzzy | supervisor) echo "uvms-$1" ;;
    uvmsctl) echo uvmsctl ;;
    launch) echo uvms-launch ;;
    sim) echo uvms-sim ;;
    discovery) echo fastdds ;;
    *) return 1 ;;
  esac
}

# Process name the kernel reports for a service (comm is cut at 15 characters).
process_of() {
  case $1 in
    discovery) name=fast-discovery-server ;;  # fastdds runs it as a child process
    *) name=$(executable_of "$1") ;;
  esac
  printf '%.15s\n' "$name"
}

has_option() {  # has_option --name ARGS...: is --name or --name=... among ARGS?
  opt=$1
  shift
  for a in "$@"; do
    case $a in "$opt" | "$opt"=*) return 0 ;; esac
  done
  return 1
}

quote() {  # prints its arguments as one POSIX-shell-quoted line
  out=
  for a in "$@"; do
    out="$out '$(printf '%s' "$a" | sed "s/'/'\\\\''/g")'"
  done
  printf '%s\n' "${out# }"
}

[ $# -ge 1 ] || die 2 "usage: uvms-entrypoint SERVICE [ARGS...]; SERVICE is one of: $SERVICES"
service=$1
shift

case $service in
  --services)
    # shellcheck disable=SC2086  # one name a line: the splitting is the point
    printf '%s\n' $SERVICES
    exit 0
    ;;
  health)
    [ $# -eq 1 ] || die 2 "usage: uvms-entrypoint health SERVICE"
    executable_of "$1" >/dev/null || die 2 "unknown service '$1' (one of: $SERVICES)"
    exec pgrep -x "$(process_of "$1")" >/dev/null
    ;;
esac

exe=$(executable_of "$service") || die 2 "unknown service '$service' (one of: $SERVICES)"

# --- DDS settings, exported so every service (and uvmsctl) sees the same.
domain=${UVMS_DOMAIN_ID:-0}
case $domain in '' | *[!0-9]*) die 2 "UVMS_DOMAIN_ID '$domain' is not a number 0..232" ;; esac
# 232 is the largest domain whose RTPS well-known ports stay below 65536 (docs/deploy.md).
[ "$domain" -le 232 ] || die 2 "UVMS_DOMAIN_ID '$domain' is not a number 0..232"
export UVMS_DDS_DOMAIN="${UVMS_DDS_DOMAIN:-$domain}"

qos=${UVMS_QOS:-udp}
case $qos in
  udp) qos_file=$UVMS_CONFIG_DIR/qos/udp.xml ;;
  default) qos_file=$UVMS_CONFIG_DIR/qos/shm_udp.xml ;;
  discovery)
    # The server is not a client of itself: discovery_client.xml's default participant
    # names `discovery` (this very server, same GUID prefix) as its remote server. It
    # gets udp.xml: UDP only, like its clients.
    if [ "$service" = discovery ]; then
      qos_file=$UVMS_CONFIG_DIR/qos/udp.xml
    else
      qos_file=$UVMS_CONFIG_DIR/qos/discovery_client.xml
    fi
    ;;
  *) die 2 "UVMS_QOS '$qos' is not one of: udp default discovery" ;;
esac
export UVMS_QOS_FILES="${UVMS_QOS_FILES:-$UVMS_CONFIG_DIR/qos/endpoints.xml,$qos_file}"
# The discovery server is Fast DDS's own tool: it reads its participant from this one.
[ "$service" != discovery ] || export FASTRTPS_DEFAULT_PROFILES_FILE="$qos_file"

scenario=${UVMS_SCENARIO:-$UVMS_CONFIG_DIR/paper.json}
out=${UVMS_OUT:-/var/lib/uvms/out}

# --- Command line.
case $service in
  plant | reference | disturbance | mpc | fuzzy | supervisor)
    if [ -n "${UVMS_CLOCK:-}" ] && ! has_option --clock "$@"; then
      set -- --clock "$UVMS_CLOCK" "$@"
    fi
    if [ -n "${UVMS_VEHICLE_ID:-}" ] && ! has_option --vehicle-id "$@"; then
      set -- --vehicle-id "$UVMS_VEHICLE_ID" "$@"
    fi
    has_option --out "$@" || set -- --out "$out" "$@"
    has_option --scenario "$@" || set -- --scenario "$scenario" "$@"
    ;;
  sim)
    # Bare `sim` runs the paper comparison; anything else goes to uvms-sim unchanged.
    [ $# -gt 0 ] || set -- paper --scenario "$scenario" --out "$out/paper"
    ;;
  discovery)
    set -- discovery -i "${UVMS_DISCOVERY_ID:-0}" -l 0.0.0.0 -p "${UVMS_DISCOVERY_PORT:-11811}" "$@"
    ;;
esac

case $exe in
  fastdds) path=$(command -v fastdds || true) ;;
  *) path=$UVMS_BIN_DIR/$exe ;;
esac

if [ "${UVMS_ENTRYPOINT_DRY_RUN:-0}" = 1 ]; then
  printf 'env UVMS_QOS_FILES=%s\n' "$UVMS_QOS_FILES"
  printf 'env UVMS_DDS_DOMAIN=%s\n' "$UVMS_DDS_DOMAIN"
  printf 'exec %s\n' "$(quote "${path:-$exe}" "$@")"
  exit 0
fi

if [ -z "$path" ] || [ ! -x "$path" ]; then
  die 127 "$exe not found (UVMS_BIN_DIR=$UVMS_BIN_DIR)"
fi
old_ifs=$IFS
IFS=,
for f in $UVMS_QOS_FILES; do
  [ -f "$f" ] || die 2 "QoS file not found: $f (UVMS_QOS_FILES)"
done
IFS=$old_ifs

if [ "$qos" = discovery ] && [ "$service" != discovery ]; then
  host=${UVMS_DISCOVERY_HOST:-discovery}
  waited=0
  until getent hosts "$host" >/dev/null 2>&1; do
    [ "$waited" -lt "${UVMS_DISCOVERY_WAIT:-30}" ] ||
      die 1 "discovery server host '$host' does not resolve (is the 'discovery' profile up?)"
    sleep 1
    waited=$((waited + 1))
  done
fi

exec "$path" "$@"
