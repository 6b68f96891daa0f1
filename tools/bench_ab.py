#!/usr/bin/python3
"""Two builds (or two QoS files, or two sets of launcher options) side by side: alternating distributed runs, medians, ratio.

  tools/bench_ab.py --a BIN_DIR[:QOS_FILE] --b BIN_DIR[:QOS_FILE] [--a-args ARGS]
                    [--b-args ARGS] [--pairs 7] [--seconds 8] [--clock lockstep|realtime] [--rate-hz 1000] [--mode-plan 0:rmpf]
                    [--scenario config/paper.json] [--domain D] [--work DIR] [--json FILE]

The machine is shared and noisy, so a comparison is only worth quoting when both sides ran
in the same minutes: each pair runs A then B (`uvms-launch run`, the scenario cut to
--seconds), and the report gives every run and the medians with their ratio B / A.
Per run: lockstep, the plant's step time p50; realtime, the state->command latency p50 and
p99, late commands, deadline misses, the plant's hold steps and the steps mpc and fuzzy computed; both, the CPU of all processes per step
(launch.json) and, when `perf stat -a` works here (root or perf_event_paranoid <= 0),
context switches per step of the whole machine. docs/performance.md ("Wake-ups") quotes it.
Exit 0; 1 when a run failed; 2 bad arguments.
"""
import argparse
import json
import os
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_scale import load, scenario  # noqa: E402  (same folder; one way to cut a scenario)


def usage_error(message):
    print(f"bench_ab: {message}", file=sys.stderr)
    sys.exit(2)


def side(text, name):
    bin_dir, _, qos = text.partition(":")
    launch = os.path.join(bin_dir, "uvms-launch")
    if not os.access(launch, os.X_OK):
        usage_error(f"--{name}: no executable uvms-launch in '{bin_dir}' "
                    "(allowed: BIN_DIR[:QOS_FILE])")
    if qos and not os.path.isfile(qos):
        usage_error(f"--{name}: QoS file '{qos}' does not exist")
    return {"name": name, "bin": bin_dir, "qos": qos, "args": []}


def qos_option(bin_dir):
    """The launcher's QoS option: --qos (a comma-separated list of XML files), or --profile
    in builds from before the QoS split (one file), so an old build can be side A."""
    out = subprocess.run([os.path.join(bin_dir, "uvms-launch"), "run", "--help"],
                         capture_output=True, text=True).stdout
    return "--qos" if "--qos" in out else "--profile"


def perf_works():
    if shutil.which("perf") is None:
        return False
    probe = subprocess.run(["perf", "stat", "-a", "-e", "context-switches", "-x,", "true"],
                           capture_output=True, text=True)
    return probe.returncode == 0


def one_run(s, args, scn, out, domain, use_perf):
    argv = [os.path.join(s["bin"], "uvms-launch"), "run", "--scenario", scn, "--out", out,
            "--clock", args.clock, "--mode-plan", args.mode_plan, "--domain", str(domain),
            "--timeout", str(int(args.seconds * 20 + 120))]
    if args.clock == "realtime":
        argv += ["--rate-hz", str(args.rate_hz)]
    if s["qos"]:
        argv += [qos_option(s["bin"]), s["qos"]]
    argv += s["args"]
    perf_out = out + ".perf"
    if use_perf:
        argv = ["perf", "stat", "-a", "-e", "context-switches", "-x,", "-o", perf_out, "--"] + argv
    with open(out + ".log", "w") as log:
        code = subprocess.run(argv, stdout=log, stderr=subprocess.STDOUT).returncode
    plant = load(os.path.join(out, "stats", "plant.stats.json"))
    launch = load(os.path.join(out, "launch.json"))
    if code != 0 or plant is None or launch is None:
        return None
    steps = max(1, int(plant.get("steps") or 0))
    r = {"cpu_us_per_step": sum(p.get("cpu_s") or 0.0 for p in launch["processes"]) / steps * 1e6}
    if args.clock == "lockstep":
        r["step_p50_us"] = plant["step_time"]["p50_us"]
    else:
        lat = plant["latency_state_to_command"]
        r.update(latency_p50_us=lat["p50_us"], latency_p99_us=lat["p99_us"],
                 late=plant["late"], deadline_misses=plant["deadline_misses"],
                 hold_steps=plant["failsafe"]["hold_steps"], plant_steps=plant["steps"])
        # Steps the controllers computed (the rest they skipped as stale): a side that
        # falls behind shows here before it shows in the plant's hold.
        for svc in ("mpc", "fuzzy"):
            st = load(os.path.join(out, "stats", f"{svc}.stats.json"))
            if st is not None:
                r[f"{svc}_steps"] = st.get("steps") or 0
    if use_perf and os.path.exists(perf_out):
        for line in open(perf_out):
            fields = line.strip().split(",")
            if len(fields) > 2 and fields[2] == "context-switches" and fields[0].isdigit():
                r["cs_per_step"] = int(fields[0]) / steps
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--a", required=True, help="BIN_DIR[:QOS_FILE] of side A (the reference)")
    ap.add_argument("--b", required=True, help="BIN_DIR[:QOS_FILE] of side B")
    ap.add_argument("--a-args", default="", help="extra uvms-launch run arguments of side A, "
                    "e.g. '--rt-priority 20'")
    ap.add_argument("--b-args", default="", help="extra uvms-launch run arguments of side B")
    ap.add_argument("--pairs", type=int, default=7)
    ap.add_argument("--seconds", type=float, default=8.0, help="simulated seconds per run")
    ap.add_argument("--clock", choices=["lockstep", "realtime"], default="lockstep")
    ap.add_argument("--rate-hz", type=float, default=1000.0)
    ap.add_argument("--mode-plan", default="0:rmpf")
    ap.add_argument("--scenario", default=os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                       "..", "config", "paper.json"))
    ap.add_argument("--domain", type=int, default=None, help="DDS domain (default: from the pid)")
    ap.add_argument("--work", default=None, help="run folders (default: a temporary one, removed)")
    ap.add_argument("--json", default=None, help="also write the report here (atomically)")
    args = ap.parse_args()
    if args.pairs < 1:
        ap.error(f"--pairs: must be >= 1 (got {args.pairs})")
    if not 0.1 <= args.seconds <= 3600:
        ap.error(f"--seconds: must be in [0.1, 3600] (got {args.seconds})")
    if args.domain is not None and not 0 <= args.domain <= 232:
        ap.error(f"--domain: must be in [0, 232] (got {args.domain})")
    sides = [side(args.a, "a"), side(args.b, "b")]
    for s, extra, name in ((sides[0], args.a_args, "a"), (sides[1], args.b_args, "b")):
        try:
            s["args"] = shlex.split(extra)
        except ValueError as e:
            usage_error(f"--{name}-args: {e} (allowed: uvms-launch run arguments, shell-quoted)")
    domain = args.domain if args.domain is not None else 100 + os.getpid() % 100
    work = args.work or tempfile.mkdtemp(prefix="uvms_bench_ab_")
    os.makedirs(work, exist_ok=True)
    scn = scenario(args.scenario, os.path.join(work, "scenario.json"), args.seconds)
    use_perf = perf_works()
    runs = {"a": [], "b": []}
    failed = 0
    for i in range(args.pairs):
        for s in sides:
            out = os.path.join(work, f"{s['name']}-{i}")
            r = one_run(s, args, scn, out, domain, use_perf)
            if r is None:
                failed += 1
                print(f"{s['name']} {i}: run failed (see {out}.log)", flush=True)
                continue
            runs[s["name"]].append(r)
            print(f"{s['name']} {i}: " + ", ".join(f"{k} {v:.1f}" for k, v in r.items()), flush=True)
    keys = sorted({k for rs in runs.values() for r in rs for k in r})
    medians = {n: {k: statistics.median([r[k] for r in rs if k in r])
                   for k in keys if any(k in r for r in rs)} for n, rs in runs.items()}
    ratio = {k: medians["b"][k] / medians["a"][k] for k in keys
             if k in medians["a"] and k in medians["b"] and medians["a"][k] != 0}
    report = {"a": sides[0], "b": sides[1], "pairs": args.pairs, "seconds": args.seconds,
              "clock": args.clock, "mode_plan": args.mode_plan, "perf": use_perf,
              "runs": runs, "median": medians, "ratio_b_over_a": ratio, "failed_runs": failed}
    print(f"{'':18} {'median A':>10} {'median B':>10} {'B / A':>7}")
    for k in keys:
        a, b = medians["a"].get(k), medians["b"].get(k)
        fmt = lambda v: f"{v:10.1f}" if v is not None else f"{'-':>10}"  # noqa: E731
        print(f"{k:18} {fmt(a)} {fmt(b)} {ratio[k]:7.2f}" if k in ratio else f"{k:18} {fmt(a)} {fmt(b)}")
    if args.json:
        tmp = args.json + ".tmp"
        with open(tmp, "w") as f:
            json.dump(report, f, indent=1)
        os.replace(tmp, args.json)
    if args.work is None:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
