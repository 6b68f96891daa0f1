#!/usr/bin/env bash
# The container topology of docker/compose.yaml without a Docker engine: every DDS
# participant in its own network namespace, joined by veths to one Linux bridge, started
# with the image's entry point (docker/entrypoint.sh), environment and UDP-only QoS file;
# the scenario runs in lockstep and its recording must equal the in-process run.
#
#   topology_test.sh REPO BIN_DIR DISCOVERY DOMAIN WORK [ctl] [DURATION]   (DOMAIN: a number, or
#   "claimed" for $UVMS_TEST_DOMAIN of tests/support/with_domains)
#     DISCOVERY  multicast: SPDP multicast over the bridge (compose's default network)
#                server:    a Fast DDS discovery server in its own namespace, every
#                           participant its client (UVMS_QOS=discovery), multicast dropped
#                           by nftables in every participant's namespace (a cloud network)
#     ctl        (or "-": none) a seventh namespace runs `uvmsctl inject` (a step on x from d/2 for 0.25 s),
#                `uvmsctl status` and `uvmsctl mode rmpf --at 3d/4` during the run
#                (scenario plan 0:mpc); compared with the in-process run of the scenario
#                plus that disturbance and plan 0:mpc, T:rmpf, T the step the supervisor
#                acknowledged
#     DURATION   simulated seconds d (default 3: the paper scenario, shortened)
#   UVMS_TEST_CLOCK=realtime (environment): the same run in real time at 1 kHz instead;
#     checked for stability (plant completed, every logged value finite, every coordinate
#     bounded by 10) and reported (tracking RMSE, deadline misses, missing commands, hold).
#   UVMS_TEST_LOSS=N (environment, 0-99): an nftables rule in every participant's namespace
#     drops N % of its outgoing unicast UDP datagrams at random (`numgen random`); the
#     lockstep recording must still equal the in-process run, and the drops are reported.
#   UVMS_TEST_INSECURE=1 (environment): every participant open, as compose with
#     UVMS_INSECURE=1; by default secured as compose is: the entry point's `credentials`
#     service fills one folder per identity and each participant reads only its own (the
#     discovery-server variant needs 1: Fast DDS 2.9.1's server does not run secured).
# Nothing outside the test's own namespaces is touched: the bridge lives in a namespace of
# its own too, so no interface of the host is created, changed or seen. Names carry the
# pid; everything is torn down on exit, also on failure or a signal. Exit 77 (skip): not
# root, no `ip netns`, or (server) no nft.
set -uo pipefail

repo=$1 bin=$2 discovery=$3 domain=$4 work=$5 ctl=${6:-} duration=${7:-3}
[ "$domain" = claimed ] && domain=${UVMS_TEST_DOMAIN:?run through tests/support/with_domains}
[ "$ctl" = - ] && ctl=  # "-": no uvmsctl, a DURATION follows
[ "$ctl" = ctl ] || [ -z "$ctl" ] || { echo "usage: $0 REPO BIN DISCOVERY DOMAIN WORK [ctl] [DURATION]"; exit 2; }
case $discovery in multicast | server) ;; *) echo "DISCOVERY must be multicast or server"; exit 2 ;; esac
insecure=${UVMS_TEST_INSECURE:-0}
case $insecure in 0 | 1) ;; *) echo "UVMS_TEST_INSECURE must be 0 or 1 (got '$insecure')"; exit 2 ;; esac
[ "$discovery" = multicast ] || [ "$insecure" = 1 ] ||
  { echo "DISCOVERY server needs UVMS_TEST_INSECURE=1 (no secured discovery server in Fast DDS 2.9.1)"; exit 2; }

skip() { echo "SKIP: $*"; exit 77; }
[ "$(id -u)" = 0 ] || skip "needs root (network namespaces)"
command -v ip >/dev/null || skip "no ip (iproute2)"
[ "$discovery" = multicast ] || command -v nft >/dev/null || skip "no nft (nftables) to block multicast"
command -v fastdds >/dev/null || [ "$discovery" = multicast ] || skip "no fastdds (fastdds-tools)"

entrypoint=$repo/docker/entrypoint.sh
tag=uvt$$                       # namespace prefix, unique per run
net=$tag-net                    # holds the bridge: the "docker network"
subnet=10.231.$((domain % 250))  # private to these namespaces, never routed anywhere
steps=$(awk -v d="$duration" 'BEGIN { printf "%d", d / 0.001 + 0.5 }')

namespaces=()
pids=()
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
note() { echo "[$(date +%T)] $*"; }

teardown() {
  local ns p
  for ns in "${namespaces[@]}"; do
    for p in $(ip netns pids "$ns" 2>/dev/null); do kill -TERM "$p" 2>/dev/null; done
  done
  sleep 0.3
  for ns in "${namespaces[@]}"; do
    for p in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$p" 2>/dev/null; done
  done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done
  # Namespaces share /dev/shm: the killed ones' Fast DDS ports (the discovery server's are
  # domain 0's, outside the claimed domain) would stay. Only files no live process locks go.
  command -v fastdds >/dev/null && fastdds shm clean >/dev/null 2>&1
  # Deleting a namespace destroys its veth ends (and with the last, the bridge's ports).
  for ns in "${namespaces[@]}"; do
    ip netns del "$ns" 2>/dev/null
    rm -rf "/etc/netns/$ns"
  done
}
trap teardown EXIT
trap 'exit 130' INT TERM

t_setup=$SECONDS
rm -rf "$work"
mkdir -p "$work/logs" "$work/stats" "$work/out"

# --- The image's file layout: config/ (the Dockerfile's COPY line), the scenario shortened.
mkdir -p "$work/image"
cp -r "$repo/config" "$work/image/config"
plan='[{"time": 0.0, "mode": "rmpf"}]'
[ -n "$ctl" ] && plan='[{"time": 0.0, "mode": "mpc"}]'
clock=${UVMS_TEST_CLOCK:-lockstep}
case $clock in lockstep | realtime) ;; *) echo "UVMS_TEST_CLOCK must be lockstep or realtime"; exit 2 ;; esac
python3 - "$repo/config/paper.json" "$work/scenario.json" "$duration" "$plan" <<'EOF' || exit 1
import json, sys
s = json.load(open(sys.argv[1]))
s["duration"] = float(sys.argv[3])
s["mode_plan"] = json.loads(sys.argv[4])
s["link_switch_time"] = s["pitch_window"] = s["duration"] / 2  # metrics windows inside the run
s.pop("clock", None)  # lockstep, the services' default
json.dump(s, open(sys.argv[2], "w"), indent=2)
EOF

# --- Network: one namespace per participant, each with lo + eth0 on the bridge.
ip netns add "$net" 2>/dev/null || skip "ip netns add failed (no network namespace support)"
namespaces+=("$net")
ip -n "$net" link set lo up
ip -n "$net" link add br0 type bridge mcast_snooping 0
ip -n "$net" link set br0 up

participants=(supervisor reference disturbance fuzzy mpc plant recorder)
[ -n "$ctl" ] && participants+=(ctl)
[ "$discovery" = server ] && participants=(discovery "${participants[@]}")
declare -A address
i=10
for p in "${participants[@]}"; do
  ip netns add "$tag-$p" || { fail "ip netns add $tag-$p"; exit 1; }
  namespaces+=("$tag-$p")
  address[$p]=$subnet.$i
  i=$((i + 1))
done
# One `ip -batch` per namespace (each ip call is slow on a loaded machine).
for p in "${participants[@]}"; do
  printf 'link add v-%s type veth peer name eth0 netns %s\nlink set v-%s master br0 up\n' "$p" "$tag-$p" "$p"
done | ip -n "$net" -batch - || { fail "veths on the bridge"; exit 1; }
for p in "${participants[@]}"; do
  # SPDP and user multicast leave through the bridge (no default route in here).
  ip -n "$tag-$p" -batch - <<EOF || { fail "addresses in $p"; exit 1; }
link set lo up
addr add ${address[$p]}/24 dev eth0
link set eth0 up
route add 224.0.0.0/4 dev eth0
EOF
done
if [ "$discovery" = server ]; then
  # The server's name from configuration, as compose's DNS gives it: `discovery` in the
  # hosts file every client namespace sees (ip netns exec bind-mounts /etc/netns/NS/hosts).
  for p in "${participants[@]}"; do
    mkdir -p "/etc/netns/$tag-$p"
    printf '127.0.0.1 localhost\n%s discovery\n' "${address[discovery]}" >"/etc/netns/$tag-$p/hosts"
  done
fi
# Counted multicast: accepted (multicast: proves discovery went that way) or dropped
# (server: as on a cloud network without multicast), in every participant's namespace.
verdict=accept
[ "$discovery" = server ] && verdict=drop
for p in "${participants[@]}"; do
  [ "$p" = discovery ] && continue
  command -v nft >/dev/null || break
  nsenter --net="/run/netns/$tag-$p" nft -f - <<EOF || fail "nft rules in $p"
table inet uvms_topology {
  chain out { type filter hook output priority 0; ip daddr 224.0.0.0/4 counter $verdict; }
  chain in { type filter hook input priority 0; ip daddr 224.0.0.0/4 counter $verdict; }
}
EOF
done

# Packet loss (UVMS_TEST_LOSS %): unicast only, so discovery (SPDP multicast) is spared.
loss=${UVMS_TEST_LOSS:-0}
case $loss in '' | *[!0-9]* | ???*) echo "UVMS_TEST_LOSS must be 0..99 (got '$loss')"; exit 2 ;; esac
if [ "$loss" -gt 0 ]; then
  command -v nft >/dev/null || skip "no nft (nftables) to drop packets"
  for p in "${participants[@]}"; do
    [ "$p" = discovery ] && continue
    nsenter --net="/run/netns/$tag-$p" nft -f - <<EOF || fail "nft loss rule in $p"
table inet uvms_loss {
  chain out { type filter hook output priority 0; meta l4proto udp ip daddr != 224.0.0.0/4 numgen random mod 100 < $loss counter drop; }
}
EOF
  done
fi

# --- The containers' environment (docker/compose.yaml x-uvms-service, the Dockerfile's
# ENV), nothing inherited from this shell.
qos=udp
[ "$discovery" = server ] && qos=discovery
container_env=(env -i PATH=/usr/local/bin:/usr/bin:/bin HOME=/tmp
  UVMS_BIN_DIR="$bin" UVMS_CONFIG_DIR="$work/image/config"
  UVMS_QOS=$qos UVMS_DOMAIN_ID="$domain" UVMS_SCENARIO="$work/scenario.json"
  UVMS_OUT="$work/out" UVMS_CLOCK="$([ "$clock" = realtime ] && echo realtime)" UVMS_VEHICLE_ID= UVMS_LOG_LEVEL=info UVMS_DISCOVERY_WAIT=10
  UVMS_INSECURE="$insecure")
profile=$work/image/config/qos/udp.xml
[ "$discovery" = server ] && profile=$work/image/config/qos/discovery_client.xml

# Secured: the credentials service's output, one folder per identity, each participant
# given only its own (compose mounts that identity's volume at /run/uvms/creds).
identity_of() { case $1 in ctl) echo uvmsctl ;; discovery) ;; *) echo "$1" ;; esac; }
if [ "$insecure" = 0 ]; then
  mkdir -p "$work/ca"
  for p in "${participants[@]}"; do
    id=$(identity_of "$p")
    [ -n "$id" ] && mkdir -p "$work/identities/$id"
  done
  "${container_env[@]}" UVMS_SECURITY_TOOLS="$repo/tools/security" UVMS_CREDENTIALS_STORE="$work/ca" \
    UVMS_CREDENTIALS_TARGETS="$work/identities" sh "$entrypoint" credentials >"$work/logs/credentials.log" 2>&1 ||
    { fail "the credentials service failed: $(cat "$work/logs/credentials.log")"; exit 1; }
fi
security_env() {  # security_env NAME: the credentials folder NAME's container mounts
  local id
  id=$(identity_of "$1")
  [ "$insecure" = 0 ] && [ -n "$id" ] && echo "UVMS_DDS_SECURITY_DIR=$work/identities/$id"
}

declare -A pid_of
start() {  # start NAME COMMAND...: in NAME's namespace, output to logs/NAME.log
  local name=$1
  shift
  # shellcheck disable=SC2046  # one NAME=VALUE word or none
  ip netns exec "$tag-$name" "${container_env[@]}" $(security_env "$name") "$@" </dev/null \
    >"$work/logs/$name.log" 2>&1 &
  pid_of[$name]=$!
  pids+=($!)
}
in_ns() {  # in_ns NAME COMMAND...: a command in NAME's namespace, the container env
  local name=$1
  shift
  # shellcheck disable=SC2046
  ip netns exec "$tag-$name" "${container_env[@]}" $(security_env "$name") "$@"
}
wait_file() {  # wait_file FILE SECONDS PID: 0 when FILE exists, 1 on timeout or PID gone
  local deadline=$((SECONDS + $2))
  while [ ! -e "$1" ]; do
    kill -0 "$3" 2>/dev/null || return 1
    [ "$SECONDS" -lt "$deadline" ] || return 1
    sleep 0.1
  done
}
show_logs() {
  local f
  for f in "$work"/logs/*.log; do
    echo "---- ${f##*/} (last lines)"
    tail -n 15 "$f"
  done
}

# --- The profile is UDP-only: no shared memory could be what makes this work.
if [ "$(in_ns plant env UVMS_ENTRYPOINT_DRY_RUN=1 sh "$entrypoint" plant | sed -n 's/^env UVMS_QOS_FILES=//p')" != "$work/image/config/qos/endpoints.xml,$profile" ]; then
  fail "the entry point does not select $profile for UVMS_QOS=$qos"
fi
grep -q '<useBuiltinTransports>false</useBuiltinTransports>' "$profile" ||
  fail "$profile keeps Fast DDS's builtin transports (SHM)"
grep -o '<type>[A-Za-z0-9]*</type>' "$profile" | grep -qv '<type>UDPv4</type>' &&
  fail "$profile declares a transport other than UDPv4"

note "namespaces, bridge and rules set up in $((SECONDS - t_setup)) s"
t0=$SECONDS
if [ "$discovery" = server ]; then
  start discovery sh "$entrypoint" discovery
  sleep 0.5
fi
# The recorder first, its readers ready before any writer exists (as uvms-launch does).
ready=$work/stats/recorder.ready
start recorder env UVMS_QOS_FILES="$profile" "$bin/uvms-recorder" \
  --scenario "$work/scenario.json" --domain "$domain" --csv "$work/run.csv" --clock "$clock" \
  --ready-file "$ready" --out "$work/stats"
wait_file "$ready" 30 "${pid_of[recorder]}" || { fail "recorder not ready"; show_logs; exit 1; }
for s in supervisor reference disturbance fuzzy mpc; do start "$s" sh "$entrypoint" "$s"; done
# The plant starts the loop once the recorder matched every other writer (VOLATILE topics)
# and waits for all six PlantState readers, as uvms-launch starts it.
wait_file "$ready.matched" 60 "${pid_of[recorder]}" ||
  { fail "the recorder did not match the services' writers in 60 s"; show_logs; exit 1; }
# The recorder's match is its readers' view. Under packet loss a writer can learn of the
# recorder's reader later (its own SEDP resend): a VOLATILE sample written before that never
# reaches the recorder (seen once at 20 %: the first 35 compensations). Let it settle.
if [ "${UVMS_TEST_LOSS:-0}" -gt 0 ]; then sleep $((1 + UVMS_TEST_LOSS / 4)); fi
note "discovery done in $((SECONDS - t0)) s; starting the plant"
# With the operator's calls the lockstep run is paced at real time: each call is a new
# participant that needs seconds of discovery, and an unpaced run on a quiet machine can end
# before the third call is answered.
pace=()
[ -n "$ctl" ] && [ "${UVMS_TEST_CLOCK:-lockstep}" = lockstep ] && pace=(--pace 1)
start plant sh "$entrypoint" plant --min-state-readers 6 "${pace[@]}"

# No participant maps a Fast DDS shared-memory segment (checked while the loop runs).
sleep 0.5
# Secured: every participant says so, with its own identity (services/runtime/src/participant.cpp).
if [ "$insecure" = 0 ]; then
  for s in supervisor reference disturbance fuzzy mpc plant recorder; do
    grep -q "dds: security on, identity '$s' from $work/identities/$s" "$work/logs/$s.log" ||
      fail "$s does not run secured with its own identity"
  done
fi
for s in supervisor reference disturbance fuzzy mpc plant recorder; do
  p=${pid_of[$s]}
  if grep -q 'fastrtps_' "/proc/$p/maps" 2>/dev/null; then fail "$s maps a Fast DDS SHM segment"; fi
done

mode_plan=
expected=$work/scenario.json
if [ -n "$ctl" ]; then
  # Three operator commands, each a new participant in the seventh namespace, timed in
  # simulation time so the lockstep result is fixed: a disturbance from d/2, the status,
  # and a switch to rmpf at 3d/4. The status comes before the switch: the switch tolerates
  # a late request (it is scheduled later) and a status asked last could find the
  # supervisor gone (ci21: the status call began 1.7 s before an 8 s run ended).
  inject_at=$(awk -v d="$duration" 'BEGIN { printf "%.3f", d * 0.5 }')
  t_call=$SECONDS
  in_ns ctl sh "$entrypoint" uvmsctl inject --axis x --shape step --amplitude 20 \
    --start "$inject_at" --duration 0.25 --timeout 20 >"$work/logs/ctl-inject.log" 2>&1 ||
    fail "uvmsctl inject (exit $?): $(head -c 300 "$work/logs/ctl-inject.log")"
  note "uvmsctl inject answered in $((SECONDS - t_call)) s"
  t_call=$SECONDS
  in_ns ctl sh "$entrypoint" uvmsctl status --timeout 20 >"$work/logs/ctl-status.log" 2>&1 ||
    fail "uvmsctl status (exit $?): $(head -c 300 "$work/logs/ctl-status.log")"
  note "uvmsctl status answered in $((SECONDS - t_call)) s"
  switch_at=$(awk -v d="$duration" 'BEGIN { printf "%.3f", d * 0.75 }')
  t_call=$SECONDS
  in_ns ctl sh "$entrypoint" uvmsctl mode rmpf --at "$switch_at" --timeout 20 >"$work/logs/ctl-mode.log" 2>&1 ||
    fail "uvmsctl mode rmpf (exit $?): $(head -c 300 "$work/logs/ctl-mode.log")"
  note "uvmsctl mode answered in $((SECONDS - t_call)) s"
  note "uvmsctl inject: $(cat "$work/logs/ctl-inject.log")"
  note "uvmsctl mode: $(cat "$work/logs/ctl-mode.log")"
  note "uvmsctl status: $(tr '\n' ' ' <"$work/logs/ctl-status.log" | head -c 300)"
  # "added id N: step on x amplitude 20 from t = T s, effective from step K": the
  # in-process run gets the same disturbance from T (it must not have started late).
  from_t=$(sed -n 's/.* from t = \([0-9.e+-]*\) s, effective.*/\1/p' "$work/logs/ctl-inject.log")
  if [ -z "$from_t" ]; then
    fail "uvmsctl inject printed no start time"
  elif ! awk -v a="$from_t" -v b="$inject_at" 'BEGIN { exit !(a == b) }'; then
    fail "the disturbance starts at t = $from_t s, not the requested $inject_at s (request too late)"
  else
    expected=$work/expected.json
    python3 - "$work/scenario.json" "$expected" "$inject_at" <<'EOF' || fail "expected scenario"
import json, sys
s = json.load(open(sys.argv[1]))
s["disturbances"].append({"id": "injected", "axis": "x", "shape": "step", "amplitude": 20.0,
                          "start": float(sys.argv[3]), "duration": 0.25})
json.dump(s, open(sys.argv[2], "w"), indent=2)
EOF
  fi
  # "accepted: switch to rmpf scheduled at step N": the in-process plan uses that step.
  step=$(sed -n 's/.*scheduled at step \([0-9]*\).*/\1/p' "$work/logs/ctl-mode.log")
  requested=$(awk -v t="$switch_at" 'BEGIN { printf "%d", t / 0.001 + 0.5 }')
  if [ -z "$step" ]; then
    fail "uvmsctl mode printed no scheduled step"
  else
    [ "$step" -ge "$requested" ] || fail "switch scheduled at step $step, before the requested $requested"
    [ "$step" -lt "$steps" ] || fail "switch scheduled at step $step, after the end of the run"
    mode_plan=0:mpc,$(awk -v k="$step" 'BEGIN { printf "%.3f", k * 0.001 }'):rmpf
  fi
fi

# --- The run ends with the plant's final state; the others exit on it.
deadline=$((SECONDS + 150 + 10 * loss))  # every lost datagram waits for a repair
for s in plant recorder supervisor reference disturbance fuzzy mpc; do
  p=${pid_of[$s]}
  while kill -0 "$p" 2>/dev/null && [ "$SECONDS" -lt "$deadline" ]; do sleep 0.2; done
  if kill -0 "$p" 2>/dev/null; then
    fail "$s still running $((SECONDS - t0)) s after the start"
    kill -TERM "$p" 2>/dev/null
  fi
  wait "$p"
  rc=$?
  [ "$rc" = 0 ] || fail "$s exited $rc"
done
note "loop of $steps steps done in $((SECONDS - t0)) s"
if [ "$discovery" = server ] && ! kill -0 "${pid_of[discovery]}" 2>/dev/null; then
  fail "the discovery server died during the run"
fi
[ "$failures" = 0 ] || { show_logs; exit 1; }

# --- Proof that the traffic crossed the bridge: every service's port carried at least one
# packet a step (lockstep: each publishes every step) and multicast went as intended.
declare -A rx_of
while read -r port packets; do rx_of[${port#v-}]=$packets; done < <(ip -n "$net" -s -j link show |
  python3 -c 'import json, sys; [print(l["ifname"], l["stats64"]["rx"]["packets"]) for l in json.load(sys.stdin)]')
for s in supervisor reference disturbance fuzzy mpc plant; do
  rx=${rx_of[$s]:-0}
  # Lockstep: every service publishes every step, but the supervisor, which follows the
  # plant's progress (a sample and its ack every 4 steps). Real time: a service may merge
  # or skip ticks under load and the loss rule drops before the bridge, so a quarter is the
  # proof.
  need=$steps
  { [ "$clock" = realtime ] || [ "$s" = supervisor ]; } && need=$((steps / 4))
  [ "$rx" -ge "$need" ] || fail "$s sent $rx packets over the bridge, fewer than $need"
  mc=$(nsenter --net="/run/netns/$tag-$s" nft list chain inet uvms_topology out 2>/dev/null | sed -n 's/.*packets \([0-9]*\).*/\1/p')
  note "$s: $rx packets onto the bridge, multicast ($verdict rule): ${mc:-?} packets"
  if [ "$discovery" = multicast ]; then
    [ "${mc:-0}" -gt 0 ] || fail "$s sent no multicast (SPDP) although multicast discovery was used"
  fi
done

if [ "$loss" -gt 0 ]; then
  dropped=0
  for s in supervisor reference disturbance fuzzy mpc plant recorder; do
    d=$(nsenter --net="/run/netns/$tag-$s" nft list chain inet uvms_loss out 2>/dev/null | sed -n 's/.*packets \([0-9]*\).*/\1/p')
    dropped=$((dropped + ${d:-0}))
  done
  note "REPORT loss $loss %: $dropped unicast datagrams dropped in all, $clock run took $((SECONDS - t0)) s"
  [ "$dropped" -gt 0 ] || fail "the $loss % loss rule dropped nothing"
fi

if [ "$clock" = realtime ]; then
  # --- Real time: stable, finite, and what the loss cost (reported, bounded loosely).
  plant_stats=$(find "$work" -name plant.stats.json | head -n 1)
  if ! python3 - "$work/run.csv" "$plant_stats" "$loss" "$steps" "$work/logs/plant.log" \
    "$work/stats/recorder.stats.json" >"$work/logs/realtime.txt" 2>&1 <<'EOF'
import csv, json, math, re, sys
rows = list(csv.DictReader(open(sys.argv[1])))
st = json.load(open(sys.argv[2]))
loss, steps = sys.argv[3], int(sys.argv[4])
bad = []
# The plant starts its clock once the loop is closed both ways (docs/reliability.md,
# "Real-time start"); a clock started on the ready timeout would hide a peer that learnt
# of the plant too late (a recorder has been left with 309 rows of 3000 that way).
closed = re.search(r"loop closed after state 0: .*", open(sys.argv[5]).read())
if closed:
    print("REPORT " + closed.group(0))
else:
    bad.append("the plant started its clock without the loop closed (see plant.log)")
joined = json.load(open(sys.argv[6])).get("joined_at_step")
if joined != 0:  # every state reader acknowledged state 0, the recorder's included
    bad.append(f"the recorder joined at step {joined}, not 0")
vals = [float(v) for r in rows for k, v in r.items() if k not in ("step", "mode")]
if not all(math.isfinite(v) for v in vals):
    bad.append("a non-finite value in the recording")
if len(rows) < 0.5 * steps:  # real time: the recorder writes the rows it could join
    bad.append(f"{len(rows)} rows of {steps} steps")
rmse = {}
for ax in ("x", "z", "pitch", "link"):
    e = [float(r["q_" + ax]) - float(r["ref_" + ax]) for r in rows]
    rmse[ax] = math.sqrt(sum(x * x for x in e) / max(1, len(e)))
    peak = max(abs(float(r["q_" + ax])) for r in rows)
    if not peak < 10.0:  # stability: bounded (the references stay within about 3)
        bad.append(f"|q_{ax}| reached {peak:.3g}: not bounded")
if not st.get("completed"):
    bad.append("the plant did not complete its run")
n = max(1, st.get("steps", 0))
print(f"REPORT realtime loss {loss} %: RMSE x {rmse['x']:.4f} m, z {rmse['z']:.4f} m, "
      f"pitch {rmse['pitch']:.4f} rad, link {rmse['link']:.4f} rad; deadline misses "
      f"{st.get('deadline_misses')} of {n} ticks ({100.0 * st.get('deadline_misses', 0) / n:.2f} %), "
      f"missing commands {st.get('missing')} ({100.0 * st.get('missing', 0) / n:.2f} %), late {st.get('late')}, "
      f"hold steps {st.get('failsafe', {}).get('hold_steps')}, rows {len(rows)}")
for b in bad:
    print("FAIL: " + b)
sys.exit(1 if bad else 0)
EOF
  then
    fail "realtime run: $(grep FAIL "$work/logs/realtime.txt" | tr '\n' ' ')"
  fi
  grep REPORT "$work/logs/realtime.txt" | while read -r line; do note "$line"; done
else
# --- Equal to the in-process run (uvms-launch compare: the same compareRuns as paper).
cmp_args=(--scenario "$expected" --csv "$work/run.csv" --out "$work/compare.json")
[ -n "$mode_plan" ] && cmp_args+=(--mode-plan "$mode_plan")
if "$bin/uvms-launch" compare "${cmp_args[@]}" >"$work/logs/compare.log" 2>&1; then
  note "recording = in-process: $(python3 -c 'import json,sys; c=json.load(open(sys.argv[1])); print("rows", c["rows"], "max_abs_diff", c["max_abs_diff"], "mode_mismatches", c["mode_mismatches"])' "$work/compare.json")"
else
  fail "recording differs from the in-process run: $(head -c 600 "$work/logs/compare.log")"
fi
rows=$(($(wc -l <"$work/run.csv") - 1))
[ "$rows" = "$steps" ] || fail "run.csv has $rows rows, expected $steps"
fi
if [ -n "$mode_plan" ]; then
  grep -q 'rmpf' "$work/run.csv" || fail "the recording never switched to rmpf"
fi

[ "$failures" = 0 ] || { show_logs; exit 1; }
note "PASS ($discovery discovery${ctl:+, uvmsctl}, $([ "$insecure" = 0 ] && echo secured || echo open)) in $((SECONDS - t0)) s"
