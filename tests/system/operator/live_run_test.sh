#!/bin/bash
# A live run the README's way, driven by the README's commands only: `uvms-launch run --clock
# realtime` in one "terminal" without a domain, uvmsctl in another finds it (the current-run
# file). Checks, each failing on the behaviour issue #18 found:
#  - status answers on the launcher's domain, every line <= 100 columns, and its headline
#    says HOLDING while the plant holds (the mpc service stopped with SIGSTOP: no command);
#  - mode rmpf / mode mpc --at 1 (in the past: said so, with the step it takes effect);
#    inject --start 1 (in the past: said so) and one that ended before now (rejected);
#  - echo uvms/health/status; record mid-run of an RMPF run: the summary's first step is the
#    file's first row and that row is marked rmpf;
#  - status --watch in a 100-column tmux pane: redrawn in place, nothing wrapped;
#  - uvmsctl plot --save: a PNG drawn from at least 1000 rows whose plant states are this
#    run's (equal to the launcher's recording at the same steps);
#  - Ctrl-C (SIGINT) stops the run (exit 0) and removes the current-run file.
# The scenario is config/paper.json with a 60 s duration (the paper's 20 s is short for the
# checks on a loaded machine). Usage: live_run_test.sh BIN_DIR REPO WORK
set -u
bin=$1 repo=$2 work=$3
rm -rf "$work" && mkdir -p "$work/state"
export UVMS_STATE_DIR=$work/state  # this test's own current-run file, not the user's
unset UVMS_DDS_DOMAIN UVMS_QOS_FILES
export PATH=$bin:$PATH
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
note() { echo "-- $*"; }
sock=uvms-live-$$
cleanup() {
  tmux -L "$sock" kill-server 2>/dev/null
  [ -n "${launch:-}" ] && kill -0 "$launch" 2>/dev/null && { kill -INT "$launch"; wait "$launch"; }
}
trap cleanup EXIT

/usr/bin/python3 - "$repo/config/paper.json" "$work/scenario.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["duration"], s["link_switch_time"], s["pitch_window"] = 60.0, 30.0, 30.0
s["mode_plan"] = [{"time": 0.0, "mode": "mpc"}]
json.dump(s, open(sys.argv[2], "w"), indent=2)
PY

# Terminal 1.
uvms-launch run --scenario "$work/scenario.json" --out "$work/live" --clock realtime >"$work/launch.log" 2>&1 &
launch=$!
for _ in $(seq 100); do [ -s "$work/state/current-run" ] && break; sleep 0.1; done
domain=$(sed -n 's/^domain=//p' "$work/state/current-run")
[ -n "$domain" ] || { cat "$work/launch.log"; fail "the launcher wrote no current-run file"; exit 1; }
grep -q "domain $domain written to $work/state/current-run" "$work/launch.log" ||
  fail "the launcher did not print its domain and the file: $(cat "$work/launch.log")"
note "launcher on domain $domain"

# Terminal 2: status until the loop runs (services start, discovery), then the checks.
ok=
for _ in $(seq 12); do
  uvmsctl status >"$work/status.txt" 2>&1 && grep -q "service" "$work/status.txt" && { ok=1; break; }
  sleep 1
done
[ -n "$ok" ] || { fail "uvmsctl status never answered: $(cat "$work/status.txt")"; exit 1; }
cat "$work/status.txt"
awk 'length > 100 { bad = 1; print "too wide (" length "): " $0 } END { exit bad }' "$work/status.txt" ||
  fail "status lines wider than 100 columns"
head -1 "$work/status.txt" | grep -q '^mpc ' || fail "status headline does not start with the mode mpc"

# json FIELD: the field of the newest `uvmsctl status --json` (empty when none).
json() {
  uvmsctl status --json 2>/dev/null | /usr/bin/python3 -c '
import json, sys
lines = [l for l in sys.stdin if l.startswith("{")]
print(json.loads(lines[-1]).get(sys.argv[1], "") if lines else "")' "$1"
}
# The loop is past step 2000 (t = 2 s), so --at 1 and --start 1 are in the past.
for _ in $(seq 30); do [ "$(json step)" -gt 2000 ] 2>/dev/null && break; sleep 1; done

out=$(uvmsctl mode rmpf 2>&1); note "mode rmpf: $out"
case $out in "accepted: switch to rmpf scheduled at step "*) ;; *) fail "mode rmpf: $out" ;; esac
out=$(uvmsctl mode mpc --at 1 2>&1); note "mode mpc --at 1: $out"
now=$(sed -n 's/.*is in the past: now step \([0-9]*\)).*/\1/p' <<<"$out")
at=$(sed -n 's/.*scheduled at step \([0-9]*\) .*/\1/p' <<<"$out")
if [ -z "$now" ] || [ -z "$at" ]; then fail "mode mpc --at 1 not reported as in the past: $out"
elif [ "$now" -le 1000 ] || [ "$at" -le "$now" ]; then fail "mode --at 1: now step $now, effect step $at"; fi
out=$(uvmsctl mode rmpf 2>&1); note "mode rmpf: $out"
grep -q "^accepted: switch to rmpf" <<<"$out" || fail "mode rmpf after mpc: $out"

out=$(uvmsctl inject --axis x --shape step --amplitude 20 --start 1 2>&1); note "inject --start 1: $out"
eff=$(sed -n 's/.*effective from step \([0-9]*\) (start in the past; now step \([0-9]*\)).*/\1 \2/p' <<<"$out")
read -r eff_step eff_now <<<"$eff"
if [ -z "$eff" ]; then fail "inject --start 1 not reported as in the past: $out"
elif [ "$eff_step" != "$eff_now" ] || [ "$eff_step" -le 1000 ]; then fail "inject --start 1: effective $eff_step, now $eff_now"; fi
out=$(uvmsctl inject --axis z --shape step --amplitude 20 --start 1 --duration 1 2>&1); rc=$?
note "inject --start 1 --duration 1: $out"
[ "$rc" = 4 ] && grep -q "ended before now" <<<"$out" || fail "an injection that ended before now: exit $rc: $out"
uvmsctl clear --all >/dev/null 2>&1 || fail "clear --all"

out=$(uvmsctl echo uvms/health/status --count 1 2>&1) || fail "echo uvms/health/status: $out"
grep -q "all_alive=" <<<"$out" || fail "echo uvms/health/status printed no health: $out"

# The plant holds while no command comes: the mpc service stopped (then continued).
mpc=$(pgrep -P "$launch" -x uvms-mpc)
if [ -z "$mpc" ]; then fail "no uvms-mpc child of the launcher"; else
  kill -STOP "$mpc"; sleep 1
  uvmsctl status >"$work/hold.txt" 2>&1
  uvmsctl status --json >"$work/hold.json" 2>&1
  kill -CONT "$mpc"
  head -1 "$work/hold.txt" | grep -q "HOLDING" || fail "status headline while the plant holds: $(head -1 "$work/hold.txt")"
  /usr/bin/python3 -c 'import json,sys; j=json.loads([l for l in open(sys.argv[1]) if l.startswith("{")][-1]); sys.exit(0 if j["holding"] is True else 1)' \
    "$work/hold.json" || fail "status --json while the plant holds: $(cat "$work/hold.json")"
fi
# The blend to rmpf is over (0.5 s) and the loop recovered.
for _ in $(seq 20); do [ "$(json mode)" = rmpf ] && [ "$(json weight)" = 1.0 ] && break; sleep 1; done
[ "$(json mode)" = rmpf ] || fail "the run is not in rmpf: $(json mode)"

# A recording started mid-run of the RMPF run.
out=$(uvmsctl record --out "$work/mid.csv" --duration 2 2>&1); note "record: $out"
first=$(sed -n 's/.* from step \([0-9]*\) to \([0-9]*\) .*/\1/p' <<<"$out")
row=$(sed -n 2p "$work/mid.csv" 2>/dev/null)
[ -n "$first" ] && [ "${row%%,*}" = "$first" ] || fail "record summary says step '$first', the file's first row is '${row%%,*}'"
[ "$(cut -d, -f3 <<<"$row")" = rmpf ] || fail "the mid-run recording of an RMPF run begins with: $(cut -d, -f1-4 <<<"$row")"

# status --watch at 100 columns: in place (one screen, its time moving), nothing wrapped.
tmux -L "$sock" new-session -d -x 100 -y 40 "env UVMS_STATE_DIR='$UVMS_STATE_DIR' PATH='$PATH' uvmsctl status --watch 0.5"
sleep 4
tmux -L "$sock" capture-pane -p -J -t 0 >"$work/watch1.txt"
sleep 1.5
tmux -L "$sock" capture-pane -p -J -t 0 >"$work/watch2.txt"
width=$(tmux -L "$sock" display -p -t 0 '#{pane_width}')
tmux -L "$sock" send-keys -t 0 C-c  # as a user stops it (a killed pane would leave shared memory)
for _ in $(seq 50); do tmux -L "$sock" has-session >/dev/null 2>&1 || break; sleep 0.1; done
tmux -L "$sock" kill-server 2>/dev/null
cat "$work/watch2.txt"
[ "$width" = 100 ] || fail "pane width $width"
for f in "$work/watch1.txt" "$work/watch2.txt"; do
  awk 'length > 100 { bad = 1; print "wrapped (" length "): " $0 } END { exit bad }' "$f" || fail "status --watch wraps at 100 columns"
  [ "$(grep -c '^  service ' "$f")" = 1 ] || fail "status --watch is not one screen in place: $(grep -c '^  service ' "$f") tables"
done
t1=$(sed -n '1s/.* t \([0-9.]*\) s .*/\1/p' "$work/watch1.txt") t2=$(sed -n '1s/.* t \([0-9.]*\) s .*/\1/p' "$work/watch2.txt")
awk -v a="$t1" -v b="$t2" 'BEGIN { exit !(b > a) }' || fail "status --watch did not refresh: t $t1 then $t2"

# The live plot, headless, checked against this run's rows.
out=$(uvmsctl plot --save "$work/live.png" --after 4 --csv "$work/plotted.csv" 2>&1); rc=$?
note "plot: $out"
[ "$rc" = 0 ] || fail "uvmsctl plot exit $rc"
read -r n s0 s1 <<<"$(sed -n 's/.*live.png: \([0-9]*\) rows, steps \([0-9]*\)\.\.\([0-9]*\),.*/\1 \2 \3/p' <<<"$out")"

# Terminal 1: Ctrl-C.
kill -INT "$launch"; wait "$launch"; rc=$?; launch=
[ "$rc" = 0 ] || fail "the launcher stopped by SIGINT exited $rc: $(tail -5 "$work/launch.log")"
[ ! -e "$work/state/current-run" ] || fail "the current-run file is left after the run"
out=$(uvmsctl status --timeout 1 2>&1)
grep -q "the default: no uvms-launch running" <<<"$out" || fail "after the run: $out"

/usr/bin/python3 - "$work/live.png" "$work/plotted.csv" "$work/live/run.csv" "${n:-0}" "${s0:--1}" "${s1:--1}" <<'PY' || fail "the plot"
import csv, sys
import matplotlib.image as mpimg
png, plotted, run, n, s0, s1 = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6])
img = mpimg.imread(png)
print(f"png {img.shape[1]}x{img.shape[0]}, {n} rows plotted, steps {s0}..{s1}")
assert n >= 1000, f"the figure was drawn from {n} rows (< 1000)"
assert img.std() > 0.01, "the figure is blank"
def rows(path):
    with open(path) as f:
        r = csv.reader(f); h = next(r)
        i = {k: j for j, k in enumerate(h)}
        return {int(x[0]): tuple(x[i[c]] for c in ("q_x", "q_z", "q_pitch", "q_link")) for x in r}
p, r = rows(plotted), rows(run)
window = [k for k in p if s0 <= k <= s1]
assert len(window) == n, f"{len(window)} rows of the recording in steps {s0}..{s1}, the plot says {n}"
common = [k for k in window if k in r]
equal = sum(p[k] == r[k] for k in common)
print(f"{equal} of {len(common)} plotted steps have the launcher's plant state")
assert len(common) >= 0.9 * n and equal >= 0.9 * len(common), "the plotted rows are not this run's"
PY

[ "$fails" = 0 ] && echo PASS || { echo "$fails failure(s)"; exit 1; }
