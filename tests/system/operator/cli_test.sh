#!/bin/bash
# uvmsctl without a running system: every bad word or number is refused with one line naming
# it (exit 2, nothing sent); every command gives up after the one stated timeout (5 s) with a
# line naming the domain, where it came from and the QoS files (exit 3); the domain of a
# running launcher is taken from its current-run file, a dead launcher's file is ignored;
# help topics and the bash completion file.
# Usage: cli_test.sh UVMSCTL COMPLETION_FILE WORK
set -u
ctl=$1 completion=$2 work=$3
rm -rf "$work" && mkdir -p "$work/state"
export UVMS_STATE_DIR=$work/state
unset UVMS_DDS_DOMAIN UVMS_QOS_FILES
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# expect CODE NEEDLE ARGS...: exit code CODE and a first line containing NEEDLE.
expect() {
  local code=$1 needle=$2 out rc
  shift 2
  out=$("$ctl" "$@" 2>&1)
  rc=$?
  out=$(printf '%s\n' "$out" | grep -v '^\[fastdds\]')  # a stale shared-memory port warning
  [ "$rc" = "$code" ] || fail "uvmsctl $*: exit $rc, expected $code: $out"
  case $out in *"$needle"*) ;; *) fail "uvmsctl $*: '$needle' not in: $out" ;; esac
  [ "$code" != 2 ] || [ "$(printf '%s\n' "$out" | wc -l)" = 1 ] || fail "uvmsctl $*: not one line: $out"
}

# --- words and numbers (exit 2 before any DDS traffic)
expect 2 "'frobnicate' is not a command" frobnicate
expect 2 "a command is required" --domain 3
expect 2 "--domain: must be a whole number 0..232 (got '-1')" --domain -1 status
expect 2 "--domain" --domain 999 status
expect 2 "--domain" --domain 0x10 status
expect 2 "QoS file '/nonexistent.xml' not found" --qos /nonexistent.xml list
expect 2 "--amplitude" inject --axis x --shape step --amplitude 0x10
expect 2 "--amplitude" inject --axis x --shape step --amplitude 1e
expect 2 "--amplitude" inject --axis x --shape step --amplitude " 5"
expect 2 "--frequency: not used by noise" inject --axis x --shape noise --amplitude 3 --frequency 3
expect 2 "--width: not used by sine" inject --axis x --shape sine --amplitude 3 --frequency 1 --width 0.1
expect 2 "--seed: not used by step" inject --axis x --shape step --amplitude 3 --seed 4
expect 2 "--phase: not used by step" inject --axis x --shape step --amplitude 3 --phase 1
expect 2 "--seed" inject --axis x --shape noise --amplitude 3 --seed 0x10
expect 2 "--at" mode mpc --at 0x10
expect 2 "--at" mode mpc --at -5
expect 2 "--timeout" status --timeout 1e
expect 2 "--timeout" echo uvms/plant/state --timeout 0
expect 2 "--vehicle-id" status --vehicle-id 0x10
expect 2 "--count" echo uvms/plant/state --count 0x10
expect 2 "--id" clear --id 0x10
expect 2 "--duration" record --out "$work/r.csv" --duration 0x10
expect 2 "--wait" topics --wait 0x1
expect 2 "--save: must name a .png" plot --save "$work/x.jpg"
expect 2 "TOPIC: 'uvms/nothing'" echo uvms/nothing
expect 2 "'nope' is not a command or topic" help nope

# --- no answer: the one default timeout, on the domain of a running launcher's file (this
# shell stands in for the launcher: the file names a live pid), named with the QoS files.
printf 'domain=231\npid=%s\nout=/runs/x\n' $$ >"$work/state/current-run"
pids=()
i=0
for cmd in "status" "mode rmpf" "list" "inject --axis x --shape step --amplitude 1" "clear --all" \
           "echo uvms/health/status --count 1" "record --out $work/none.csv"; do
  ( start=$(date +%s.%N)
    # shellcheck disable=SC2086
    out=$("$ctl" $cmd 2>&1); rc=$?
    end=$(date +%s.%N)
    echo "$rc" >"$work/rc.$i"; echo "$out" >"$work/out.$i"; echo "$start $end" >"$work/time.$i" ) &
  pids+=($!)
  i=$((i + 1))
done
wait "${pids[@]}"
i=0
for cmd in status mode list inject clear echo record; do
  rc=$(cat "$work/rc.$i") out=$(grep -v '^\[fastdds\]' "$work/out.$i")
  read -r start end <"$work/time.$i"
  took=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.1f", b - a }')
  echo "$cmd: exit $rc after $took s: $out"
  [ "$rc" = 3 ] || fail "$cmd with nothing running: exit $rc, expected 3"
  awk -v t="$took" 'BEGIN { exit !(t >= 4.9 && t < 9.5) }' || fail "$cmd gave up after $took s, not the stated 5 s"
  case $out in *"within 5 s"*|*"for 5 s"*) ;; *) fail "$cmd: the timeout is not named: $out" ;; esac
  case $out in *"domain 231 (the running uvms-launch, pid $$, run /runs/x), QoS "*endpoints.xml*) ;;
    *) fail "$cmd: domain, its source or the QoS files not named: $out" ;; esac
  i=$((i + 1))
done
[ ! -e "$work/none.csv" ] || fail "record with nothing running wrote a file"

# A launcher that died without removing its file: ignored, the default domain is named.
printf 'domain=231\npid=999999\nout=/runs/x\n' >"$work/state/current-run"
expect 3 "domain 0 (the default: no uvms-launch running)" status --timeout 1
env_out=$(UVMS_DDS_DOMAIN=7 "$ctl" status --timeout 1 2>&1)
case $env_out in *"domain 7 (\$UVMS_DDS_DOMAIN)"*) ;; *) fail "UVMS_DDS_DOMAIN not named: $env_out" ;; esac
expect 3 "domain 9 (--domain)" --domain 9 status --timeout 1

# --- help topics
expect 0 "chirp" help shapes
expect 0 "uvms/health/status" help topics
expect 0 "4  rejected" help exit-codes
expect 0 "--watch" help status

# --- bash completion: the commands the binary has, shapes after --shape, topics after echo
complete_words() {
  bash -c 'source "$1"; shift; COMP_WORDS=("$@"); COMP_CWORD=$(($# - 1)); _uvmsctl; echo "${COMPREPLY[*]}"' _ "$completion" "$@"
}
commands=$("$ctl" --help | awk '/^Subcommands:/ { on = 1; next } on && NF { print $1 }' | sort | tr '\n' ' ')
completed=$(complete_words uvmsctl "" | tr ' ' '\n' | grep -v '^--' | sort | tr '\n' ' ')
[ "$completed" = "$commands" ] || fail "completion of a command: '$completed', the binary has '$commands'"
[ "$(complete_words uvmsctl in)" = inject ] || fail "completion of 'in': $(complete_words uvmsctl in)"
[ "$(complete_words uvmsctl inject --shape no)" = noise ] || fail "completion of --shape no"
[ "$(complete_words uvmsctl echo uvms/health/s)" = uvms/health/status ] || fail "completion of echo uvms/health/s"
[ "$(complete_words uvmsctl --domain 3 mode r)" = rmpf ] || fail "completion of mode r after --domain 3"
case " $(complete_words uvmsctl status --) " in *" --watch "*) ;; *) fail "status options lack --watch" ;; esac
topics=$("$ctl" help topics | awk 'NR > 1 { print $1 }' | sort | tr '\n' ' ')
completed=$(complete_words uvmsctl echo "" | tr ' ' '\n' | sort | tr '\n' ' ')
[ "$completed" = "$topics" ] || fail "completion of echo's topic: '$completed', help topics: '$topics'"

[ "$fails" = 0 ] && echo PASS || { echo "$fails failure(s)"; exit 1; }
