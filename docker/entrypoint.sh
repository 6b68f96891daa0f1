#!/bin/sh
# uvms-entrypoint: the container's entry point, also usable outside a container (e.g. from
# a network-namespace test): UVMS_BIN_DIR and UVMS_CONFIG_DIR point at a build tree.
#
#   uvms-entrypoint SERVICE [ARGS...]   run SERVICE with the defaults below, ARGS passed on
#   uvms-entrypoint health SERVICE      exit 0 if SERVICE's process is running (healthcheck)
#   uvms-entrypoint --services          print the service names, one a line
#
# SERVICE: plant reference disturbance mpc fuzzy supervisor (the DDS services), uvmsctl,
# launch, sim (the in-process simulator), discovery (a Fast DDS discovery server),
# credentials (writes every service's DDS Security credentials, then exits).
#
# Secured by default: the DDS services and uvmsctl run with the DDS Security credentials of
# their identity (the service's name; uvmsctl for the tools) from UVMS_DDS_SECURITY_DIR,
# which the `credentials` service fills (docs/security.md). UVMS_INSECURE=1 runs them open.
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
#   UVMS_INSECURE    [0]    1: no DDS Security (anyone who reaches the network can command
#                    the vehicle); 0: secured
#   UVMS_DDS_SECURITY_DIR [/run/uvms/creds]  this container's credentials (secured only)
#   UVMS_CREDENTIALS_WAIT [60]  seconds a secured service waits for them to appear
#   UVMS_SECURITY_TOOLS [/usr/local/lib/uvms/security]  gen-credentials, provision-credentials
#   UVMS_CREDENTIALS_STORE [/var/lib/uvms/ca], UVMS_CREDENTIALS_TARGETS [/run/uvms/identities]
#                    SERVICE credentials: the CAs' folder, and one folder per identity
#   UVMS_SECURITY_PROTECTION [payload]  governance of a first generation (payload | full)
#   UVMS_ENTRYPOINT_DRY_RUN=1  print the environment and command instead of running it
# An option already among ARGS is not added again. Exit 2: bad service name or setting.
set -eu

UVMS_BIN_DIR=${UVMS_BIN_DIR:-/usr/local/bin}
UVMS_CONFIG_DIR=${UVMS_CONFIG_DIR:-/usr/local/share/uvms/config}
SERVICES="plant reference disturbance mpc fuzzy supervisor uvmsctl launch sim discovery credentials"
UVMS_SECURITY_TOOLS=${UVMS_SECURITY_TOOLS:-/usr/local/lib/uvms/security}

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
    credentials) echo provision-credentials ;;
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

# --- DDS Security (docs/security.md): on unless UVMS_INSECURE=1.
insecure=${UVMS_INSECURE:-0}
case $insecure in 0 | 1) ;; *) die 2 "UVMS_INSECURE '$insecure' is not 0 or 1" ;; esac
secured=0
case $service in plant | reference | disturbance | mpc | fuzzy | supervisor | uvmsctl) [ "$insecure" = 1 ] || secured=1 ;; esac
if [ "$insecure" = 1 ] && [ -n "${UVMS_DDS_SECURITY_DIR:-}" ]; then
  die 2 "UVMS_INSECURE=1 and UVMS_DDS_SECURITY_DIR are both set (choose one)"
fi
if [ "$secured" = 1 ]; then
  # The discovery-server protocol of Fast DDS 2.9.1 has no DDS Security (it came in 2.10).
  [ "$qos" != discovery ] ||
    die 2 "UVMS_QOS=discovery needs UVMS_INSECURE=1: Fast DDS 2.9.1's discovery server does not run secured"
  export UVMS_DDS_SECURITY_DIR="${UVMS_DDS_SECURITY_DIR:-/run/uvms/creds}"
  identity=$service
fi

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
  credentials)
    set -- "${UVMS_CREDENTIALS_STORE:-/var/lib/uvms/ca}" "${UVMS_CREDENTIALS_TARGETS:-/run/uvms/identities}" \
      --protection "${UVMS_SECURITY_PROTECTION:-payload}" "$@"
    ;;
esac

case $exe in
  fastdds) path=$(command -v fastdds || true) ;;
  provision-credentials) path=$UVMS_SECURITY_TOOLS/$exe ;;
  *) path=$UVMS_BIN_DIR/$exe ;;
esac

if [ "${UVMS_ENTRYPOINT_DRY_RUN:-0}" = 1 ]; then
  printf 'env UVMS_QOS_FILES=%s\n' "$UVMS_QOS_FILES"
  printf 'env UVMS_DDS_DOMAIN=%s\n' "$UVMS_DDS_DOMAIN"
  printf 'env UVMS_DDS_SECURITY_DIR=%s\n' "${UVMS_DDS_SECURITY_DIR:-}"
  printf 'exec %s\n' "$(quote "${path:-$exe}" "$@")"
  exit 0
fi

if [ "$service" = credentials ] && [ "$insecure" = 1 ]; then
  printf 'uvms-entrypoint: UVMS_INSECURE=1: no credentials written\n' >&2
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

if [ "$secured" = 1 ]; then
  # The credentials service may still be writing: wait for this identity's files, the
  # governance last (provision-credentials writes it last).
  dir=$UVMS_DDS_SECURITY_DIR
  wait_s=${UVMS_CREDENTIALS_WAIT:-60}
  case $wait_s in '' | *[!0-9]*) die 2 "UVMS_CREDENTIALS_WAIT '$wait_s' is not a number of seconds" ;; esac
  waited=0
  until [ -f "$dir/$identity/identity.key" ] && [ -f "$dir/$identity/permissions.p7s" ] &&
    [ -f "$dir/governance.p7s" ]; do
    [ "$waited" -lt "$wait_s" ] ||
      die 1 "no DDS Security credentials for '$identity' in $dir after ${wait_s} s (the 'credentials' service writes them; UVMS_INSECURE=1 runs open)"
    sleep 1
    waited=$((waited + 1))
  done
elif [ "$insecure" = 1 ]; then
  case $service in plant | reference | disturbance | mpc | fuzzy | supervisor | uvmsctl)
    printf 'uvms-entrypoint: UVMS_INSECURE=1: %s runs without DDS Security\n' "$service" >&2 ;;
  esac
fi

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
