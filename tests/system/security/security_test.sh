#!/usr/bin/env bash
# DDS Security system tests (docs/security.md), driven by ctest (tests/system/security).
#   credentials  tools/security/gen-credentials: output, CA separation, signatures, grants,
#                refusal to overwrite, --ca-from rotation; leaves WORK/creds for the others
#   fail_closed  a process told to run secured with missing credentials refuses to start
#   all_pairs    eight secured participants started at once, three times: every one
#                authenticates the seven others (the Fast DDS 2.9.1 discovery race)
#   secured_run  the same short lockstep run open and secured (UDP only, both captured):
#                results bit-identical; intruders without credentials, with a service
#                identity, and with forged permissions are refused while a real tool works;
#                the secured capture has none of the plaintext the open one has
# Environment (set by CMake): UVMS_ROOT UVMS_BIN_DIR UVMS_INTRUDER UVMS_CTL UVMS_SECURITY_WORK
set -euo pipefail

: "${UVMS_ROOT:?}" "${UVMS_BIN_DIR:?}" "${UVMS_INTRUDER:?}" "${UVMS_CTL:?}" "${UVMS_SECURITY_WORK:?}"
GEN="$UVMS_ROOT/tools/security/gen-credentials"
WORK="$UVMS_SECURITY_WORK"
CREDS="$WORK/creds"
UDP_XML="$UVMS_ROOT/config/qos/udp.xml"
failures=0

fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
pass() { echo "ok: $*"; }
check() {  # description command...
  local what="$1"; shift
  if "$@"; then pass "$what"; else fail "$what"; fi
}
finish() { [ "$failures" -eq 0 ] || { echo "$failures check(s) failed" >&2; exit 1; }; echo "all checks passed"; }

# Two domains of the block tests/support/with_domains claimed for this run.
domain_base=${UVMS_TEST_DOMAIN:?run through tests/support/with_domains}

test_credentials() {
  mkdir -p "$WORK"
  rm -rf "$CREDS" "$WORK/rotated"
  check "gen-credentials writes a new folder" "$GEN" "$CREDS" --days 30
  local id
  for id in plant reference disturbance mpc fuzzy supervisor recorder uvmsctl; do
    for f in identity.pem identity.key permissions.xml permissions.p7s; do
      [ -s "$CREDS/$id/$f" ] || fail "$id/$f missing"
    done
  done
  check "no temporary folder left" bash -c "! ls -d '$WORK'/.creds.tmp-* 2>/dev/null"
  # Separate CAs: each verifies only what it signed.
  check "identity CA verifies identities" openssl verify -CAfile "$CREDS/identity_ca.pem" "$CREDS/mpc/identity.pem"
  check "permissions CA does not verify identities" \
    bash -c "! openssl verify -CAfile '$CREDS/permissions_ca.pem' '$CREDS/mpc/identity.pem' >/dev/null 2>&1"
  check "the two CAs differ" bash -c "! cmp -s '$CREDS/identity_ca.pem' '$CREDS/permissions_ca.pem'"
  check "governance signed by the permissions CA" openssl smime -verify -in "$CREDS/governance.p7s" \
    -CAfile "$CREDS/permissions_ca.pem" -out /dev/null
  check "permissions signed by the permissions CA" openssl smime -verify -in "$CREDS/uvmsctl/permissions.p7s" \
    -CAfile "$CREDS/permissions_ca.pem" -out /dev/null
  check "permissions not verifiable with the identity CA" bash -c "! openssl smime -verify \
    -in '$CREDS/mpc/permissions.p7s' -CAfile '$CREDS/identity_ca.pem' -out /dev/null 2>/dev/null"
  check "governance: payloads, discovery and liveliness encrypted, no unauthenticated participants" bash -c "
    grep -q '<data_protection_kind>ENCRYPT' '$CREDS/governance.xml' &&
    grep -q '<discovery_protection_kind>ENCRYPT' '$CREDS/governance.xml' &&
    grep -q '<liveliness_protection_kind>ENCRYPT' '$CREDS/governance.xml' &&
    grep -q '<enable_write_access_control>true' '$CREDS/governance.xml' &&
    grep -q '<enable_read_access_control>true' '$CREDS/governance.xml' &&
    grep -q '<allow_unauthenticated_participants>false' '$CREDS/governance.xml'"
  check "default protection: no message or submessage layer (docs/security.md)" bash -c "
    grep -q '<rtps_protection_kind>NONE' '$CREDS/governance.xml' &&
    grep -q '<metadata_protection_kind>NONE' '$CREDS/governance.xml' &&
    grep -q '\"protection\": \"payload\"' '$CREDS/manifest.json'"
  check "--protection full also encrypts messages and submessages" bash -c "
    '$GEN' '$WORK/full' --protection full >/dev/null &&
    grep -q '<rtps_protection_kind>ENCRYPT' '$WORK/full/governance.xml' &&
    grep -q '<metadata_protection_kind>ENCRYPT' '$WORK/full/governance.xml' &&
    grep -q '<data_protection_kind>ENCRYPT' '$WORK/full/governance.xml' &&
    openssl smime -verify -in '$WORK/full/governance.p7s' -CAfile '$WORK/full/permissions_ca.pem' -out /dev/null 2>/dev/null"
  rm -rf "$WORK/full"
  check "identity key readable by its owner only" test "$(stat -c %a "$CREDS/mpc/identity.key")" = 600
  check "certificate subject is CN=mpc,O=uvms-rmpf" test \
    "$(openssl x509 -in "$CREDS/mpc/identity.pem" -noout -subject -nameopt RFC2253)" = "subject=CN=mpc,O=uvms-rmpf"
  # Grants: only the tools identity publishes requests; each service its own topics.
  for id in plant reference disturbance mpc fuzzy supervisor recorder; do
    if grep -q -e 'mode_request</topic>' -e 'disturbance/request</topic>' "$CREDS/$id/permissions.xml"; then
      fail "$id may publish a request topic"
    fi
  done
  check "every writer in docs/topics.md has its grant, requests only uvmsctl" python3 - "$UVMS_ROOT/docs/topics.md" "$CREDS" <<'EOF'
import os, re, sys
writers = {"plant": ["plant"], "reference generator": ["reference"], "disturbance injector": ["disturbance"],
           "fuzzy compensator": ["fuzzy"], "mpc core": ["mpc"], "supervisor": ["supervisor"], "tools": ["uvmsctl"],
           "every service": ["plant", "reference", "disturbance", "mpc", "fuzzy", "supervisor"],
           "every service and the recorder": ["plant", "reference", "disturbance", "mpc", "fuzzy",
                                              "supervisor", "recorder"]}
grants = {}
for ident in os.listdir(sys.argv[2]):
    f = os.path.join(sys.argv[2], ident, "permissions.xml")
    if os.path.isfile(f):
        pub = re.search(r"<publish>(.*?)</publish>", open(f).read(), re.S)
        grants[ident] = set(re.findall(r"<topic>([^<]+)</topic>", pub.group(1))) if pub else set()
bad, rows = [], 0
for line in open(sys.argv[1]):
    m = re.match(r"\| `(uvms/[^`]+)` \| [^|]+ \| ([^|]+) \|", line)
    if not m or m.group(1).startswith("uvms/bench/"):
        continue
    rows += 1
    for who in m.group(2).split(","):
        who = re.sub(r"\s*\(.*\)", "", who).strip()
        if re.fullmatch(r"[0-9.]+ Hz", who):  # the row's rate, not a writer
            continue
        for ident in writers.get(who, [who] if who in grants else ["?" + who]):
            if m.group(1) not in grants.get(ident, set()):
                bad.append(f"{ident} lacks {m.group(1)}")
for ident, topics in grants.items():
    for t in ("uvms/supervisor/mode_request", "uvms/disturbance/request"):
        if t in topics and ident != "uvmsctl":
            bad.append(f"{ident} may publish {t}")
print(f"{rows} topic rows checked; problems: {bad}")
sys.exit(1 if bad or rows < 10 else 0)
EOF
  check "uvmsctl may publish both request topics" bash -c "
    grep -q 'uvms/supervisor/mode_request</topic>' '$CREDS/uvmsctl/permissions.xml' &&
    grep -q 'uvms/disturbance/request</topic>' '$CREDS/uvmsctl/permissions.xml'"
  check "mpc publishes the command, not the state" bash -c "
    grep -q 'uvms/control/command</topic>' '$CREDS/mpc/permissions.xml' &&
    ! grep -q 'uvms/plant/state</topic>' '$CREDS/mpc/permissions.xml'"
  check "grant valid for --days 30" grep -q "<not_after>$(date -u -d '+30 days' +%Y-%m-%d)" \
    "$CREDS/mpc/permissions.xml"
  # Refusals leave the folder untouched.
  local before; before=$(sha256sum "$CREDS/manifest.json")
  "$GEN" "$CREDS" >/dev/null 2>&1 && fail "overwrite without --force accepted" || {
    [ $? -eq 2 ] && pass "overwrite without --force refused (exit 2)" || fail "overwrite refusal exit code"; }
  "$GEN" "$WORK/bad" --days 0 >/dev/null 2>&1 && fail "--days 0 accepted" || {
    [ $? -eq 2 ] && pass "--days 0 refused (exit 2)" || fail "--days 0 exit code"; }
  "$GEN" "$WORK/bad" --domains 5-300 >/dev/null 2>&1 && fail "--domains 5-300 accepted" || {
    [ $? -eq 2 ] && pass "--domains 5-300 refused (exit 2)" || fail "--domains exit code"; }
  "$GEN" "$WORK/bad" --protection sign >/dev/null 2>&1 && fail "--protection sign accepted" || {
    [ $? -eq 2 ] && pass "--protection sign refused (exit 2)" || fail "--protection exit code"; }
  check "refused runs changed nothing" test "$(sha256sum "$CREDS/manifest.json")" = "$before"
  check "refused runs wrote nothing" test ! -e "$WORK/bad"
  # Rotation: same CAs, new identities.
  check "--ca-from rotation" "$GEN" "$WORK/rotated" --ca-from "$CREDS"
  check "rotation keeps the CAs" cmp -s "$CREDS/identity_ca.pem" "$WORK/rotated/identity_ca.pem"
  check "rotation issues new identities" bash -c "! cmp -s '$CREDS/mpc/identity.pem' '$WORK/rotated/mpc/identity.pem'"
  check "rotated identity verifies against the old CA" openssl verify -CAfile "$CREDS/identity_ca.pem" \
    "$WORK/rotated/mpc/identity.pem"
  check "--force replaces a folder" "$GEN" "$WORK/rotated" --force
  check "replaced folder has new CAs" bash -c "! cmp -s '$CREDS/identity_ca.pem' '$WORK/rotated/identity_ca.pem'"
  finish
}

test_fail_closed() {
  local out code
  out=$(UVMS_DDS_SECURITY_DIR="$WORK/does-not-exist" "$UVMS_CTL" --domain "$domain_base" status --timeout 1 2>&1) && code=0 || code=$?
  check "uvmsctl with a missing credentials folder exits 1 (got $code)" test "$code" -eq 1
  check "the error names the missing file" grep -q "does-not-exist/identity_ca.pem not found" <<<"$out"
  out=$(UVMS_DDS_SECURITY_DIR="$CREDS" UVMS_DDS_IDENTITY=nobody "$UVMS_INTRUDER" --domain "$domain_base" --window 0.1 2>&1)
  check "an unknown identity is refused" grep -q '"participant":"refused".*nobody/identity.pem not found' <<<"$out"
  finish
}

# Eight secured participants, one per identity, start at the same moment; after the window
# each reports how many remote participants it authenticated. Stock Fast DDS 2.9.1 left at
# least one pair unauthenticated (and so deaf for good) in most such starts; with the
# workaround of uvms::runtime every start must give 7 x 8 (docs/security.md).
test_all_pairs() {
  local ids=(plant reference disturbance mpc fuzzy supervisor recorder uvmsctl) round id
  mkdir -p "$WORK/pairs"
  for round in 1 2 3; do
    for id in "${ids[@]}"; do
      UVMS_DDS_SECURITY_DIR="$CREDS" UVMS_DDS_IDENTITY=$id "$UVMS_INTRUDER" --domain "$domain_base" --read \
        --window 10 --fixes >"$WORK/pairs/$round-$id.json" 2>"$WORK/pairs/$round-$id.err" &
    done
    wait
    for id in "${ids[@]}"; do
      local j
      j=$(grep '^{' "$WORK/pairs/$round-$id.json" | tail -n 1)
      check "start $round: $id authenticated the 7 others ($j)" python3 -c '
import json,sys; f=json.loads(sys.argv[1])["fixes"]; sys.exit(0 if f["active"] and f["authenticated"] == 7 else 1)' "$j"
    done
  done
  finish
}

count_in() { grep -a -c -F -- "$1" "$2" || true; }

# Starts tcpdump on every interface for the UDP ports of domain $1 (RTPS: 7400 + 250 d ...).
start_capture() {  # domain file
  local lo=$((7400 + 250 * $1)) hi=$((7400 + 250 * $1 + 249))
  tcpdump -i any -U -s 0 -w "$2" "udp and portrange $lo-$hi" >"$2.log" 2>&1 &
  capture_pid=$!
  local i
  for i in $(seq 1 50); do grep -q "listening on" "$2.log" 2>/dev/null && return 0; sleep 0.1; done
  echo "tcpdump did not start: $(cat "$2.log")" >&2
  return 1
}
stop_capture() { sleep 0.5; kill -INT "$capture_pid" 2>/dev/null || true; wait "$capture_pid" 2>/dev/null || true; }

test_secured_run() {
  command -v tcpdump >/dev/null || { echo "tcpdump missing (Debian package tcpdump)" >&2; exit 1; }
  # Capturing and a private /dev/shm need root; ctest reports the test as skipped (77).
  [ "$(id -u)" -eq 0 ] || { echo "SKIP: needs root (tcpdump, unshare -m)" >&2; exit 77; }
  local run="$WORK/run-$$"
  rm -rf "$WORK"/run-*
  mkdir -p "$run"
  # Short scenario: the paper's cut to 1 s (link mass switch at 0.5 s), MPC -> RMPF at 0.5 s.
  python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); s["duration"]=1.0; s["link_switch_time"]=0.5
json.dump(s,open(sys.argv[2],"w"))' \
    "$UVMS_ROOT/config/paper.json" "$run/short.json"
  export UVMS_QOS_FILES="$UDP_XML"  # UDP only: every byte goes over a socket
  local plain_domain=$domain_base secure_domain=$((domain_base + 1))
  unset UVMS_DDS_SECURITY_DIR UVMS_DDS_IDENTITY
  # Each run gets a private /dev/shm (mount namespace): the launcher counts Fast DDS SHM
  # files that appear during the run, and other tests on the machine make some.
  local launch=(unshare -m sh -c 'mount -t tmpfs -o size=64m uvms-shm /dev/shm && exec "$0" "$@"'
                "$UVMS_BIN_DIR/uvms-launch" run --scenario "$run/short.json" --mode-plan 0:mpc,0.5:rmpf
                --qos "$UDP_XML" --clock lockstep --timeout 150)

  # 1. Open run, captured.
  start_capture "$plain_domain" "$run/plain.pcap"
  local code=0
  env -u UVMS_DDS_SECURITY_DIR "${launch[@]}" --out "$run/plain" --domain "$plain_domain" \
    >"$run/plain.log" 2>&1 || code=$?
  stop_capture
  check "open run exit 0 (got $code)" test "$code" -eq 0

  # 2. Rogue credentials: the mpc identity (valid certificate) with permissions to publish
  #    everything, signed by a permissions CA of the attacker's (governance re-signed too).
  local forged="$run/forged"
  mkdir -p "$forged/mpc" "$forged/ca"
  cp "$CREDS/identity_ca.pem" "$forged/"
  cp "$CREDS/mpc/identity.pem" "$CREDS/mpc/identity.key" "$forged/mpc/"
  openssl req -x509 -new -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -sha256 -days 1 \
    -subj "/O=uvms-rmpf/CN=uvms permissions CA" -keyout "$forged/ca/permissions_ca.key" \
    -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" -out "$forged/permissions_ca.pem" 2>/dev/null
  openssl smime -sign -in "$CREDS/governance.xml" -text -out "$forged/governance.p7s" \
    -signer "$forged/permissions_ca.pem" -inkey "$forged/ca/permissions_ca.key"
  cat >"$forged/mpc/permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="forged">
      <subject_name>CN=mpc,O=uvms-rmpf</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2099-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
        <publish><topics><topic>*</topic></topics><partitions><partition>*</partition></partitions></publish>
        <subscribe><topics><topic>*</topic></topics><partitions><partition>*</partition></partitions></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  openssl smime -sign -in "$forged/mpc/permissions.xml" -text -out "$forged/mpc/permissions.p7s" \
    -signer "$forged/permissions_ca.pem" -inkey "$forged/ca/permissions_ca.key"

  # 3. Secured run, captured; the plant starts 12 s late so the intruders act while every
  #    other service is up and would apply a request. The unauthenticated ones (none,
  #    forged) go on trying into the loop (each writer waits its own window); the
  #    authenticated ones (mpc identity, tools) are gone before the loop starts:
  #    with Fast DDS 2.9.1 a secured participant that leaves mid-run (matched as a reader)
  #    was seen to cost the recorder the last samples of a writer ("Cannot encrypt
  #    HEARTBEAT"), which would make the comparison below fail for a reason other than
  #    the one tested (docs/security.md, known issues).
  start_capture "$secure_domain" "$run/secure.pcap"
  # One attempt, no retries: a pair of secured participants that never connects (the Fast
  # DDS 2.9.1 discovery race, docs/security.md) stalls the lockstep loop and fails the test
  # after 30 s without a new row.
  # Paced to 0.1 x real time, so the 1 s loop lasts 10 s after the plant's start and the
  # unauthenticated intruders' windows end inside it on a fast machine too.
  "${launch[@]}" --security "$CREDS" --out "$run/secure" --domain "$secure_domain" --late plant:12 \
    --pace 0.1 --stall-timeout 30 >"$run/secure.log" 2>&1 &
  local launch_pid=$!
  local i
  for i in $(seq 1 1200); do  # 120 s
    [ -e "$run/secure/stats/recorder.ready.matched" ] && break
    kill -0 "$launch_pid" 2>/dev/null || break
    sleep 0.1
  done
  check "secured services up (recorder matched every writer)" test -e "$run/secure/stats/recorder.ready.matched"

  local d=$secure_domain
  ( env -u UVMS_DDS_SECURITY_DIR "$UVMS_INTRUDER" --domain "$d" --read --write mode,disturbance,command \
      --window 4 >"$run/i_none.json" 2>"$run/i_none.err" ) &
  local p1=$!
  ( rc=0; env -u UVMS_DDS_SECURITY_DIR "$UVMS_CTL" --domain "$d" mode rmpf --timeout 4 \
      >"$run/ctl_none.out" 2>&1 || rc=$?; echo "$rc" >"$run/ctl_none.rc" ) &
  local p2=$!
  ( rc=0; UVMS_DDS_SECURITY_DIR="$CREDS" UVMS_DDS_IDENTITY=mpc "$UVMS_CTL" --domain "$d" mode hold \
      --timeout 4 >"$run/ctl_mpc.out" 2>&1 || rc=$?; echo "$rc" >"$run/ctl_mpc.rc" ) &
  local p3=$!
  ( UVMS_DDS_SECURITY_DIR="$CREDS" UVMS_DDS_IDENTITY=mpc "$UVMS_INTRUDER" --domain "$d" \
      --write mode,disturbance,state --window 4 >"$run/i_mpc.json" 2>"$run/i_mpc.err" ) &
  local p4=$!
  ( UVMS_DDS_SECURITY_DIR="$forged" UVMS_DDS_IDENTITY=mpc "$UVMS_INTRUDER" --domain "$d" --read \
      --write mode,disturbance,command --window 4 >"$run/i_forged.json" 2>"$run/i_forged.err" ) &
  local p5=$!
  # Positive controls: the real tools identity reads the status and the state.
  ( rc=0; UVMS_DDS_SECURITY_DIR="$CREDS" "$UVMS_CTL" --domain "$d" status --json --timeout 4 \
      >"$run/ctl_tools.out" 2>&1 || rc=$?; echo "$rc" >"$run/ctl_tools.rc" ) &
  local p6=$!
  ( UVMS_DDS_SECURITY_DIR="$CREDS" UVMS_DDS_IDENTITY=uvmsctl "$UVMS_INTRUDER" --domain "$d" --read --window 6 \
      --fixes >"$run/i_tools.json" 2>"$run/i_tools.err" ) &
  local p7=$!
  wait "$p3" "$p4" "$p6" "$p7" || true
  local before_plant=0
  [ -e "$run/secure/logs/plant.log" ] || before_plant=1
  wait "$p1" "$p2" "$p5" || true
  local alive=0
  kill -0 "$launch_pid" 2>/dev/null && alive=1
  code=0
  wait "$launch_pid" || code=$?
  stop_capture
  check "secured run exit 0 (got $code; $run/secure.log)" test "$code" -eq 0
  # Every pair of the seven secured participants connected: the supervisor hears every
  # service (a deaf pair with it shows as "never heard" to the end).
  check "supervisor heard every service ($(grep 'health:' "$run/secure/logs/supervisor.log" | tail -n 1))" \
    bash -c "! grep 'health:' '$run/secure/logs/supervisor.log' | tail -n 1 | grep -q 'never heard'"
  check "authenticated intruders and tools had finished before the plant started" test "$before_plant" -eq 1
  check "the run was still going when the unauthenticated intruders gave up" test "$alive" -eq 1

  # Fast DDS prints its security errors on stdout too: the result is the last JSON line.
  result() { grep '^{' "$1" | tail -n 1; }
  local j
  j=$(result "$run/i_none.json")
  check "no credentials: nothing matched, nothing received ($j)" test \
    "$j" = '{"participant":"created","writers":{"mode":"unmatched","disturbance":"unmatched","command":"unmatched"},"received":{"status":0,"state":0}}'
  check "uvmsctl without credentials: no answer, exit 3 (got $(cat "$run/ctl_none.rc"))" test "$(cat "$run/ctl_none.rc")" -eq 3
  check "uvmsctl as mpc: mode request refused by access control, exit 1 (got $(cat "$run/ctl_mpc.rc"))" \
    test "$(cat "$run/ctl_mpc.rc")" -eq 1
  j=$(result "$run/i_mpc.json")
  check "mpc identity: request writers and a plant-state writer refused ($j)" test \
    "$j" = '{"participant":"created","writers":{"mode":"refused","disturbance":"refused","state":"refused"}}'
  j=$(result "$run/i_forged.json")
  if [[ "$j" == *'"participant":"refused"'* ]]; then
    pass "forged permissions: participant refused locally ($j)"
  else
    check "forged permissions: nothing matched, nothing received ($j)" test \
      "$j" = '{"participant":"created","writers":{"mode":"unmatched","disturbance":"unmatched","command":"unmatched"},"received":{"status":0,"state":0}}'
  fi
  check "tools identity: uvmsctl status answers (exit $(cat "$run/ctl_tools.rc"))" test "$(cat "$run/ctl_tools.rc")" -eq 0
  j=$(result "$run/i_tools.json")
  check "tools identity: receives the status ($j)" python3 -c '
import json,sys; r=json.loads(sys.argv[1])["received"]; sys.exit(0 if r["status"] > 0 else 1)' "$j"
  # The Fast DDS 2.9.1 workarounds ran in a real secured participant: it discovered and
  # authenticated the six services through the serialised path, and reused session keys.
  check "tools identity: Fast DDS workarounds active, matches serialised, keys reused ($j)" python3 -c '
import json,sys; f=json.loads(sys.argv[1])["fixes"]
sys.exit(0 if f["active"] and f["discovered"] >= 6 and f["authenticated"] >= 6 and f["reused"] > 0 and f["derived"] > 0 else 1)' "$j"

  # Results: bit-identical recordings (any accepted request or command would change them).
  check "secured run.csv is bit-identical to the open run.csv" cmp "$run/plain/run.csv" "$run/secure/run.csv"
  check "secured run equals the in-process run (uvms-launch compare, 1e-9)" "$UVMS_BIN_DIR/uvms-launch" compare \
    --scenario "$run/secure/scenario.json" --csv "$run/secure/run.csv" --out "$run/compare.json"
  check "the recording has the whole run" test "$(wc -l <"$run/secure/run.csv")" -ge 1000

  # Wire: patterns in the open capture (so the search can find them) and none secured.
  local pattern
  # A payload string (the status reason) and a discovery string (a type name) that no
  # intruder sends itself (the open intruder's own discovery is plaintext). Topic names are
  # no good: the signed permissions documents, exchanged in the clear during the
  # authentication handshake, list them (docs/security.md).
  for pattern in "plan t=" "uvms::Compensation"; do
    local n_plain n_secure
    n_plain=$(count_in "$pattern" "$run/plain.pcap")
    n_secure=$(count_in "$pattern" "$run/secure.pcap")
    check "'$pattern' in the open capture ($n_plain packets)" test "$n_plain" -gt 0
    check "'$pattern' not in the secured capture ($n_secure)" test "$n_secure" -eq 0
  done
  # The secured capture did see the run: participant announcements stay readable (names).
  check "secured capture saw the secured participants" test "$(count_in "uvms_plant" "$run/secure.pcap")" -gt 0
  [ "$failures" -eq 0 ] && rm -rf "$run/forged"
  finish
}

case "${1:-}" in
  credentials) test_credentials ;;
  fail_closed) test_fail_closed ;;
  all_pairs) test_all_pairs ;;
  secured_run) test_secured_run ;;
  *) echo "usage: $0 credentials|fail_closed|all_pairs|secured_run" >&2; exit 2 ;;
esac
