#!/usr/bin/env bash
# docker/entrypoint.sh outside a container: validation (exit 2), the defaults it adds, a
# real exec of stand-in executables from UVMS_BIN_DIR (no image, engine or network), the
# secured default (credentials waited for, UVMS_INSECURE=1 to opt out) and the credentials
# service (tools/security/provision-credentials for real).
#   entrypoint_test.sh REPO [health]
set -uo pipefail

repo=$1
mode=${2:-run}
entrypoint=$repo/docker/entrypoint.sh
# `health` is pgrep over the PID namespace, as in a container: run that part in a private
# one where possible (root), so other tests' real services do not answer for the stand-in.
if [ "$mode" = health ] && [ -z "${UVMS_TEST_PIDNS:-}" ] &&
  unshare --pid --fork --mount-proc true 2>/dev/null; then
  exec unshare --pid --fork --mount-proc env UVMS_TEST_PIDNS=1 bash "$0" "$@"
fi
tmp=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  rm -rf "$tmp"
}
trap cleanup EXIT
passed=0
failed=0
ok() {
  passed=$((passed + 1))
}
bad() {
  printf 'FAIL: %s\n' "$*"
  failed=$((failed + 1))
}
expect_eq() {  # expect_eq WHAT EXPECTED ACTUAL
  if [ "$2" = "$3" ]; then ok; else bad "$1: expected '$2', got '$3'"; fi
}

# A sandbox config dir and stand-in executables that record their arguments and the
# DDS environment, one item a line, and exit with $FAKE_EXIT.
mkdir -p "$tmp/bin" "$tmp/config/qos"
cp "$repo/config/qos/endpoints.xml" "$repo/config/qos/udp.xml" "$repo/config/qos/shm_udp.xml" \
  "$repo/config/qos/discovery_client.xml" "$tmp/config/qos/"
for exe in uvms-plant uvms-reference uvms-disturbance uvms-mpc uvms-fuzzy uvms-supervisor \
  uvmsctl uvms-launch uvms-sim; do
  cat >"$tmp/bin/$exe" <<'EOF'
#!/bin/sh
{
  echo "argv0=${0##*/}"
  for a in "$@"; do echo "arg=$a"; done
  echo "env UVMS_QOS_FILES=${UVMS_QOS_FILES:-}"
  echo "env UVMS_DDS_DOMAIN=${UVMS_DDS_DOMAIN:-}"
  echo "env UVMS_LOG_LEVEL=${UVMS_LOG_LEVEL:-}"
  echo "env UVMS_DDS_SECURITY_DIR=${UVMS_DDS_SECURITY_DIR:-}"
} >"$FAKE_RECORD"
exit "${FAKE_EXIT:-0}"
EOF
  chmod +x "$tmp/bin/$exe"
done
export UVMS_BIN_DIR=$tmp/bin UVMS_CONFIG_DIR=$tmp/config FAKE_RECORD=$tmp/record
unset UVMS_DOMAIN_ID UVMS_DDS_DOMAIN UVMS_QOS UVMS_QOS_FILES FASTRTPS_DEFAULT_PROFILES_FILE UVMS_SCENARIO \
  UVMS_OUT UVMS_CLOCK UVMS_VEHICLE_ID UVMS_LOG_LEVEL UVMS_ENTRYPOINT_DRY_RUN UVMS_INSECURE \
  UVMS_DDS_SECURITY_DIR UVMS_CREDENTIALS_WAIT UVMS_CREDENTIALS_STORE UVMS_CREDENTIALS_TARGETS \
  UVMS_SECURITY_PROTECTION
export UVMS_SECURITY_TOOLS=$repo/tools/security

run() {  # run ARGS...: entrypoint under sh (dash on Debian); sets rc, out, err
  sh "$entrypoint" "$@" >"$tmp/out" 2>"$tmp/err"
  rc=$?
  out=$(cat "$tmp/out")
  err=$(cat "$tmp/err")
}
expect_usage_error() {  # expect_usage_error WHAT: exit 2, one line on stderr, nothing on stdout
  expect_eq "$1: exit code" 2 "$rc"
  expect_eq "$1: stderr lines" 1 "$(printf '%s\n' "$err" | grep -c .)"
  expect_eq "$1: stdout" "" "$out"
  case $err in uvms-entrypoint:*) ok ;; *) bad "$1: message '$err' does not name uvms-entrypoint" ;; esac
}
recorded() { grep -c -x -F "$1" "$tmp/record"; }

if [ "$mode" = health ]; then
  # A stand-in whose name is longer than the kernel's 15-character comm. It takes its
  # sleep down with it on SIGTERM, so no orphan holds ctest's output pipe.
  cat >"$tmp/bin/uvms-disturbance" <<'EOF'
#!/bin/sh
trap 'kill "$child"; exit 0' TERM
sleep 30 &
child=$!
wait "$child"
EOF
  "$tmp/bin/uvms-disturbance" >/dev/null 2>&1 &
  pids+=($!)
  sleep 0.3
  run health disturbance
  expect_eq "health of a running uvms-disturbance" 0 "$rc"
  kill "${pids[0]}"
  wait "${pids[0]}" 2>/dev/null
  sleep 0.2
  if [ -z "${UVMS_TEST_PIDNS:-}" ] && pgrep -x uvms-disturbanc >/dev/null; then
    echo "no private PID namespace and another uvms-disturbance runs: 'stopped' not checked"
  else
    run health disturbance
    expect_eq "health after it stopped" 1 "$rc"
  fi
  run health bogus
  expect_usage_error "health bogus"
  printf '%d passed, %d failed\n' "$passed" "$failed"
  [ "$failed" -eq 0 ]
  exit
fi

# Credentials for every identity, as the credentials service leaves them: the services below
# run secured, the default.
mkdir -p "$tmp/store" "$tmp/ids"
for id in plant reference disturbance mpc fuzzy supervisor uvmsctl; do mkdir -p "$tmp/ids/$id"; done
UVMS_CREDENTIALS_STORE=$tmp/store UVMS_CREDENTIALS_TARGETS=$tmp/ids sh "$entrypoint" credentials \
  >"$tmp/out" 2>"$tmp/err" || bad "credentials service failed: $(cat "$tmp/err")"

# --- Rejections: exit 2 with one line, before anything runs.
run bogus
expect_usage_error "unknown service"
case $err in *"'bogus'"*plant*) ok ;; *) bad "unknown service: message '$err' lacks the name and the choices" ;; esac
UVMS_ENTRYPOINT_DRY_RUN=1 run bogus
expect_usage_error "unknown service in dry run"
run
expect_usage_error "no service"
UVMS_DOMAIN_ID=233 run plant
expect_usage_error "domain 233"
UVMS_DOMAIN_ID=x1 run plant
expect_usage_error "domain x1"
UVMS_QOS=shm run plant
expect_usage_error "UVMS_QOS=shm"
if [ -e "$tmp/record" ]; then bad "a rejected call ran an executable"; else ok; fi

# --- Dry run: defaults, nothing executed.
UVMS_ENTRYPOINT_DRY_RUN=1 run plant
expect_eq "dry run: secured by default" "env UVMS_DDS_SECURITY_DIR=/run/uvms/creds" \
  "$(printf '%s\n' "$out" | grep '^env UVMS_DDS_SECURITY_DIR')"
expect_eq "dry run exit" 0 "$rc"
expect_eq "dry run QoS" "env UVMS_QOS_FILES=$tmp/config/qos/endpoints.xml,$tmp/config/qos/udp.xml" \
  "$(printf '%s\n' "$out" | grep '^env UVMS_QOS_FILES')"
expect_eq "dry run command" \
  "exec '$tmp/bin/uvms-plant' '--scenario' '$tmp/config/paper.json' '--out' '/var/lib/uvms/out'" \
  "$(printf '%s\n' "$out" | grep '^exec ')"
if [ -e "$tmp/record" ]; then bad "dry run executed the service"; else ok; fi

# --- Real exec of each DDS service: defaults added, arguments passed on unchanged (spaces
# included), the DDS environment exported, the service's exit code returned.
for s in plant reference disturbance mpc fuzzy supervisor; do
  rm -f "$tmp/record"
  UVMS_DDS_SECURITY_DIR=$tmp/ids/$s UVMS_DOMAIN_ID=7 UVMS_OUT=$tmp/out UVMS_LOG_LEVEL=debug FAKE_EXIT=5 \
    run "$s" --rate-hz 500 "two words"
  expect_eq "$s: exit code passed through" 5 "$rc"
  expect_eq "$s: executable" 1 "$(recorded "argv0=uvms-$s")"
  expect_eq "$s: args" "arg=--scenario|arg=$tmp/config/paper.json|arg=--out|arg=$tmp/out|arg=--rate-hz|arg=500|arg=two words" \
    "$(grep '^arg=' "$tmp/record" | paste -sd'|')"
  expect_eq "$s: domain" 1 "$(recorded "env UVMS_DDS_DOMAIN=7")"
  expect_eq "$s: QoS" 1 "$(recorded "env UVMS_QOS_FILES=$tmp/config/qos/endpoints.xml,$tmp/config/qos/udp.xml")"
  expect_eq "$s: log level" 1 "$(recorded "env UVMS_LOG_LEVEL=debug")"
  expect_eq "$s: its own credentials" 1 "$(recorded "env UVMS_DDS_SECURITY_DIR=$tmp/ids/$s")"
done
export UVMS_DDS_SECURITY_DIR=$tmp/ids/mpc  # the mpc runs below

# Options given are not added twice; optional settings become options; presets and
# explicit values of the DDS environment.
UVMS_VEHICLE_ID=3 UVMS_CLOCK=realtime UVMS_QOS=default run mpc --scenario=/s.json --out /o
expect_eq "explicit options" "arg=--vehicle-id|arg=3|arg=--clock|arg=realtime|arg=--scenario=/s.json|arg=--out|arg=/o" \
  "$(grep '^arg=' "$tmp/record" | paste -sd'|')"
expect_eq "UVMS_QOS=default" 1 "$(recorded "env UVMS_QOS_FILES=$tmp/config/qos/endpoints.xml,$tmp/config/qos/shm_udp.xml")"
UVMS_VEHICLE_ID=3 run mpc --vehicle-id 4
expect_eq "explicit --vehicle-id wins" "arg=--scenario|arg=$tmp/config/paper.json|arg=--out|arg=/var/lib/uvms/out|arg=--vehicle-id|arg=4" \
  "$(grep '^arg=' "$tmp/record" | paste -sd'|')"
UVMS_DDS_SECURITY_DIR=$tmp/ids/fuzzy UVMS_DOMAIN_ID=7 UVMS_DDS_DOMAIN=9 \
  UVMS_QOS_FILES=$tmp/config/qos/shm_udp.xml run fuzzy
expect_eq "explicit UVMS_DDS_DOMAIN wins" 1 "$(recorded "env UVMS_DDS_DOMAIN=9")"
expect_eq "explicit QoS files win" 1 "$(recorded "env UVMS_QOS_FILES=$tmp/config/qos/shm_udp.xml")"
UVMS_INSECURE=1 UVMS_DDS_SECURITY_DIR= UVMS_QOS=discovery UVMS_DISCOVERY_HOST=localhost run supervisor
expect_eq "UVMS_QOS=discovery (server host resolves)" 0 "$rc"
expect_eq "UVMS_QOS=discovery QoS" 1 "$(recorded "env UVMS_QOS_FILES=$tmp/config/qos/endpoints.xml,$tmp/config/qos/discovery_client.xml")"

# Tools: arguments unchanged; bare `sim` runs the paper comparison into $UVMS_OUT/paper.
UVMS_DDS_SECURITY_DIR=$tmp/ids/uvmsctl run uvmsctl inject --axis x "a b"
expect_eq "uvmsctl args" "arg=inject|arg=--axis|arg=x|arg=a b" "$(grep '^arg=' "$tmp/record" | paste -sd'|')"
run launch --help
expect_eq "launch args" "argv0=uvms-launch|arg=--help" "$(grep -E '^(argv0|arg)=' "$tmp/record" | paste -sd'|')"
UVMS_OUT=/data run sim
expect_eq "bare sim" "arg=paper|arg=--scenario|arg=$tmp/config/paper.json|arg=--out|arg=/data/paper" \
  "$(grep '^arg=' "$tmp/record" | paste -sd'|')"
run sim paper --no-robustness
expect_eq "sim with args" "arg=paper|arg=--no-robustness" "$(grep '^arg=' "$tmp/record" | paste -sd'|')"

# --- Security. Missing credentials: one line naming the identity and the folder, after
# UVMS_CREDENTIALS_WAIT, and nothing runs.
rm -f "$tmp/record"
UVMS_DDS_SECURITY_DIR=$tmp/nothing UVMS_CREDENTIALS_WAIT=1 run plant
expect_eq "no credentials: exit" 1 "$rc"
expect_eq "no credentials: stderr lines" 1 "$(printf '%s\n' "$err" | grep -c .)"
case $err in *"'plant'"*"$tmp/nothing"*UVMS_INSECURE=1*) ok ;; *) bad "no credentials: message '$err'" ;; esac
if [ -e "$tmp/record" ]; then bad "a service without credentials ran"; else ok; fi
# Credentials that appear while the service waits (the credentials service still writing).
rm -f "$tmp/record"
mkdir -p "$tmp/late"
(sleep 1 && cp -r "$tmp/ids/mpc/." "$tmp/late/") &
pids+=($!)
UVMS_DDS_SECURITY_DIR=$tmp/late UVMS_CREDENTIALS_WAIT=20 run mpc
expect_eq "credentials that appear late: exit" 0 "$rc"
expect_eq "credentials that appear late: ran" 1 "$(recorded "env UVMS_DDS_SECURITY_DIR=$tmp/late")"
# Another identity's folder is not enough: mpc needs mpc/.
UVMS_DDS_SECURITY_DIR=$tmp/ids/plant UVMS_CREDENTIALS_WAIT=0 run mpc
expect_eq "another identity's credentials: exit" 1 "$rc"
# The opt-out, and what it may not be combined with.
rm -f "$tmp/record"
UVMS_INSECURE=1 UVMS_DDS_SECURITY_DIR= run plant
expect_eq "UVMS_INSECURE=1: exit" 0 "$rc"
expect_eq "UVMS_INSECURE=1: no credentials" 1 "$(recorded "env UVMS_DDS_SECURITY_DIR=")"
case $err in *"without DDS Security"*) ok ;; *) bad "UVMS_INSECURE=1: no warning ('$err')" ;; esac
UVMS_INSECURE=yes run plant
expect_usage_error "UVMS_INSECURE=yes"
UVMS_INSECURE=1 run plant
expect_usage_error "UVMS_INSECURE=1 with UVMS_DDS_SECURITY_DIR"
UVMS_QOS=discovery UVMS_DISCOVERY_HOST=localhost run supervisor
expect_usage_error "UVMS_QOS=discovery secured"
case $err in *UVMS_INSECURE=1*) ok ;; *) bad "UVMS_QOS=discovery secured: message '$err'" ;; esac
# The simulator and the launcher are not DDS participants of the deployment: no wait.
UVMS_DDS_SECURITY_DIR= run sim paper
expect_eq "sim needs no credentials" 0 "$rc"
# The credentials service: the files of each identity only, the key private, the CAs kept
# by a second start, a folder that names no identity refused, and nothing with UVMS_INSECURE=1.
expect_eq "credentials: mpc's folder" "governance.p7s identity_ca.pem mpc/identity.key mpc/identity.pem mpc/permissions.p7s permissions_ca.pem" \
  "$(cd "$tmp/ids/mpc" && find . -type f | sed 's#^\./##' | sort | paste -sd' ')"
expect_eq "credentials: key mode" 600 "$(stat -c %a "$tmp/ids/mpc/mpc/identity.key")"
openssl verify -CAfile "$tmp/ids/uvmsctl/identity_ca.pem" "$tmp/ids/uvmsctl/uvmsctl/identity.pem" >/dev/null 2>&1 &&
  ok || bad "credentials: uvmsctl's certificate does not verify against its CA"
ca_before=$(sha256sum <"$tmp/store/current/identity_ca.pem")
key_before=$(sha256sum <"$tmp/ids/mpc/mpc/identity.key")
UVMS_CREDENTIALS_STORE=$tmp/store UVMS_CREDENTIALS_TARGETS=$tmp/ids run credentials
expect_eq "credentials again: exit" 0 "$rc"
expect_eq "credentials again: CA kept" "$ca_before" "$(sha256sum <"$tmp/store/current/identity_ca.pem")"
expect_eq "credentials again: identity kept" "$key_before" "$(sha256sum <"$tmp/ids/mpc/mpc/identity.key")"
mkdir -p "$tmp/ids2/mpc" "$tmp/ids2/nobody"
UVMS_CREDENTIALS_STORE=$tmp/store UVMS_CREDENTIALS_TARGETS=$tmp/ids2 run credentials
expect_eq "credentials for 'nobody': exit" 2 "$rc"
if [ -e "$tmp/ids2/mpc/governance.p7s" ]; then bad "credentials for 'nobody' wrote mpc's"; else ok; fi
mkdir -p "$tmp/store3" "$tmp/ids3/mpc"
UVMS_INSECURE=1 UVMS_DDS_SECURITY_DIR= UVMS_CREDENTIALS_STORE=$tmp/store3 UVMS_CREDENTIALS_TARGETS=$tmp/ids3 run credentials
expect_eq "credentials with UVMS_INSECURE=1: exit" 0 "$rc"
expect_eq "credentials with UVMS_INSECURE=1: nothing written" "" "$(find "$tmp/store3" "$tmp/ids3" -type f)"

# Missing executable or QoS file: one line, no exec.
rm "$tmp/bin/uvms-plant"
run plant
expect_eq "missing executable: exit" 127 "$rc"
case $err in *"uvms-plant not found"*) ok ;; *) bad "missing executable: message '$err'" ;; esac
rm "$tmp/config/qos/udp.xml"
run mpc
expect_eq "missing QoS file: exit" 2 "$rc"

printf '%d passed, %d failed\n' "$passed" "$failed"
[ "$failed" -eq 0 ]
