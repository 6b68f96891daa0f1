#!/usr/bin/python3
"""Scale and length measurements of tools/bench (docs/performance.md, "Scale" and "Length").
Writes <raw>/scale.json and <raw>/length.json; tools/bench_report.py reads them.

  tools/bench_scale.py --bin build/bin --raw build/bench-raw [--quick] [--vehicles 1,4,16,64]
                       [--rt-vehicles 1,2,4,8,16] [--lengths 20,200,2000] [--skip-scale]
                       [--skip-length]

- scale (lockstep, default N = 1, 4, 16, 64): `uvms-launch run --vehicles N` (seven processes,
  each serving all N vehicles with one event loop) of the paper scenario cut to --steps
  steps, RMPF; per N the wall time of the loop and the CPU time of every process of the run
  (rusage of the launcher's children). Each vehicle's plant starts once its own peers
  matched, so the vehicles' loops need not start together: us_per_vehicle_step = the
  span from the first plant's state 0 to the last plant's end (loop_start/end_unix_s of
  the plants' stats) / (N x steps), i.e. the machine's throughput in vehicle-steps while
  the fleet runs (N = 1: the loop's wall time per step). plant_step_p50_us_median (the
  median over vehicles of the plant's step p50) is kept beside it. cpu_us_per_vehicle_step
  = CPU seconds of the whole run, start-up included / (N x steps). A run that fails or times out ends the ladder (the
  larger N are recorded as not run, with the reason).
- scale_realtime (100 Hz, default N = 1, 4, 16, 64): the same with --clock realtime
  --rate-hz 100; N holds 100 Hz
  when every vehicle's plant had no deadline miss and at most 1 % of its steps with a late
  or missing command.
- length: `uvms-sim paper --no-robustness` (MPC and RMPF, both recordings streamed to disk)
  for each simulated length; wall time and peak RSS of the process (getrusage of the child);
  plus the distributed lockstep runs of scale N=1 and of the 20 s lockstep bench run when
  present (peak RSS of every service from launch.json).
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import time


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def scenario(src, dst, duration):
    s = json.load(open(src))
    s["duration"] = float(duration)
    if duration <= 10.0:  # metric windows inside the run (they do not change the loop)
        s["link_switch_time"] = duration / 2
        s["pitch_window"] = duration / 2
    with open(dst, "w") as f:
        json.dump(s, f, indent=1)
    return dst


def run_child(argv, log, timeout):
    """Runs argv; returns (exit code or None on timeout, wall s, CPU s, peak RSS kB) of that
    child and the descendants it waited for (wait4: per child, not the max over every child
    this script ever had, which RUSAGE_CHILDREN would give)."""
    t0 = time.monotonic()
    code = None
    with open(log, "w") as lf:
        p = subprocess.Popen(argv, stdout=lf, stderr=subprocess.STDOUT)
        deadline = t0 + timeout
        while True:
            pid, status, ru = os.wait4(p.pid, os.WNOHANG)
            if pid == p.pid:
                code = os.waitstatus_to_exitcode(status)
                break
            if time.monotonic() > deadline:
                p.terminate()
                try:
                    _, status, ru = os.wait4(p.pid, 0)
                except ChildProcessError:
                    pass
                code = None
                break
            time.sleep(0.05)
        p.returncode = 0 if code is None else code  # reaped above: keep Popen from waiting
    wall = time.monotonic() - t0
    return code, wall, ru.ru_utime + ru.ru_stime, ru.ru_maxrss


def vehicle_dirs(out, n):
    """The folders holding one vehicle's stats/ (N = 1: out itself; per-vehicle hosting:
    out/vehicle-<id>; shared: out/vehicle-<id> or, in groups, out/vehicles-<a>-<b>/vehicle-<id>)."""
    if n == 1:
        return [out]
    found = []
    for root, dirs, _ in os.walk(out):
        for d in dirs:
            if d.startswith("vehicle-") and os.path.isdir(os.path.join(root, d, "stats")):
                found.append(os.path.join(root, d))
    return sorted(found)


def run_dirs(out):
    """Every folder with a launch.json of a single run (one with processes)."""
    found = []
    for root, _, files in os.walk(out):
        if "launch.json" in files and (load(os.path.join(root, "launch.json")) or {}).get("processes"):
            found.append(root)
    return found


def processes_rss(out):
    l = load(os.path.join(out, "launch.json")) or {}
    return {p["name"]: p.get("max_rss_kb") for p in l.get("processes", []) if p.get("started")}


def scale(args, scn, clock):
    rows = []
    stop_reason = None
    ladder = args.vehicles if clock == "lockstep" else args.rt_vehicles
    for n in ladder:
        if stop_reason:
            rows.append({"vehicles": n, "run": False, "reason": stop_reason})
            continue
        # Start-up alone grows with N (56 participants of shared hosting took 4 min here
        # before the first state) and so does the run (64 vehicles: 15-19 min), so the bound
        # does too.
        timeout = max(args.timeout, 120 + 30 * n)
        out = os.path.join(args.raw, f"scale-{clock}-{n}")
        shutil.rmtree(out, ignore_errors=True)
        argv = [os.path.join(args.bin, "uvms-launch"), "run", "--scenario", scn, "--out", out,
                "--clock", clock, "--mode-plan", "0:rmpf", "--vehicle-id", "1",
                "--timeout", str(timeout)]
        if clock == "realtime":
            argv += ["--rate-hz", "100"]
        if n > 1:
            # A process serving many vehicles flushes every vehicle's last samples at the end:
            # give it longer than the default 2 s before SIGKILL.
            argv += ["--vehicles", str(n), "--hosting", args.hosting, "--grace", "20"]
            if args.hosting == "shared" and args.vehicles_per_process:
                argv += ["--vehicles-per-process", str(args.vehicles_per_process)]
        if args.qos:
            argv += ["--qos", args.qos]
        print(f"[bench] scale {clock} N={n}", file=sys.stderr, flush=True)
        code, wall, cpu, _ = run_child(argv, out + ".log", timeout + 120)
        stats = [load(os.path.join(d, "stats", "plant.stats.json")) for d in vehicle_dirs(out, n)]
        done = [s for s in stats if s and s.get("completed")]
        runs = run_dirs(out)
        row = {"vehicles": n, "run": True, "exit_code": code, "wall_s": round(wall, 3),
               "cpu_s": round(cpu, 3), "processes": 7 * len(runs), "completed_vehicles": len(done),
               "hosting": args.hosting if n > 1 else "single",
               "vehicles_per_process": min(args.vehicles_per_process or n, n) if args.hosting == "shared" else 1,
               "qos": args.qos or "default"}
        rss = []
        for d in runs:
            rss += [v for v in processes_rss(d).values() if v]
        row["max_rss_kb_per_process"] = max(rss) if rss else None
        row["sum_rss_kb"] = sum(rss) if rss else None
        steps = done[0].get("steps") if done else None
        row["steps"] = steps
        # Exit 5 (Fast DDS SHM files left in /dev/shm, possibly by other runs on a shared
        # machine) is noted, not a failure of the loop.
        row["shm_leftover"] = code == 5
        if code not in (0, 5) or len(done) != n:
            row["reason"] = (f"exit {code}" if code is not None else "timed out") + \
                            f", {len(done)} of {n} vehicles completed (see <build>/bench-raw/{os.path.basename(out)}.log)"
            stop_reason = f"N={n} failed: {row['reason']}"
            rows.append(row)
            continue
        if clock == "lockstep":
            p50 = sorted(s["step_time"]["p50_us"] for s in done)
            med = p50[len(p50) // 2]
            row["plant_step_p50_us_median"] = med
            starts = [s.get("loop_start_unix_s") or 0 for s in done]
            ends = [s.get("loop_end_unix_s") or 0 for s in done]
            if all(starts) and all(ends):
                span = max(ends) - min(starts)
                row["loop_span_s"] = round(span, 3)
                row["us_per_vehicle_step"] = 1e6 * span / (n * steps)
            else:  # stats from a build before the loop timestamps
                row["us_per_vehicle_step"] = med / n
            row["cpu_us_per_vehicle_step"] = 1e6 * cpu / (n * steps) if steps else None
        else:
            worst = 0.0
            misses = 0
            for s in done:
                # missing: steps whose command was not there at the next tick (a late one
                # is counted there too, so late is not added again).
                bad = s.get("missing", 0) / max(1, s.get("steps", 1))
                worst = max(worst, bad)
                misses += s.get("deadline_misses", 0)
            lat = sorted(s["latency_state_to_command"]["p50_us"] for s in done)
            row["late_or_missing_fraction_worst"] = worst
            row["deadline_misses"] = misses
            row["latency_p50_us_median"] = lat[len(lat) // 2]
            row["holds_100hz"] = misses == 0 and worst <= 0.01
        rows.append(row)
    return rows


def length(args):
    rows = []
    for secs in args.lengths:
        d = os.path.join(args.raw, f"length-{secs:g}")
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        scn = scenario(args.scenario, os.path.join(d, "scenario.json"), secs)
        print(f"[bench] length {secs:g} s in process", file=sys.stderr, flush=True)
        code, wall, cpu, maxrss = run_child(
            [os.path.join(args.bin, "uvms-sim"), "paper", "--scenario", scn, "--out",
             os.path.join(d, "out"), "--no-robustness"], os.path.join(d, "sim.log"),
            args.timeout * 4)
        csv = os.path.join(d, "out", "rmpf.csv")
        size = os.path.getsize(csv) if os.path.exists(csv) else None
        rows.append({"mode": "inprocess", "simulated_s": secs, "exit_code": code,
                     "wall_s": round(wall, 3), "cpu_s": round(cpu, 3),
                     "peak_rss_kb": maxrss, "steps_per_run": int(round(secs / 0.001)),
                     "runs": 2, "wall_us_per_step": 1e6 * wall / (2 * secs / 0.001),
                     "recording_bytes_per_run": size})
        shutil.rmtree(os.path.join(d, "out"), ignore_errors=True)  # GBs at 2000 s
    # Distributed: the lockstep runs already made (peak RSS of each service, wall time).
    for name, secs in (("scale-lockstep-1", args.steps / 1000.0), ("lockstep-rmpf", args.lock_seconds)):
        out = os.path.join(args.raw, name)
        l = load(os.path.join(out, "launch.json"))
        st = load(os.path.join(out, "stats", "plant.stats.json"))
        if not l or not st or not st.get("completed"):
            continue
        rss = processes_rss(out)
        rows.append({"mode": "distributed lockstep", "simulated_s": secs,
                     "exit_code": l.get("exit_code"), "wall_s": l.get("wall_seconds"),
                     "peak_rss_kb": max(v for v in rss.values() if v) if rss else None,
                     "peak_rss_kb_per_process": rss, "steps_per_run": st.get("steps"),
                     "runs": 1, "wall_us_per_step": 1e6 * l.get("wall_seconds", 0) / max(1, st.get("steps", 1))})
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--raw", required=True)
    ap.add_argument("--scenario", default=os.path.join(os.path.dirname(__file__), "..", "config", "paper.json"))
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--vehicles", default=None)
    ap.add_argument("--rt-vehicles", default=None)
    ap.add_argument("--lengths", default=None)
    ap.add_argument("--steps", type=int, default=None, help="lockstep scale run length [steps]")
    ap.add_argument("--lock-seconds", type=float, default=20.0)
    ap.add_argument("--timeout", type=int, default=300, help="per run [s]")
    ap.add_argument("--skip-scale", action="store_true")
    ap.add_argument("--skip-length", action="store_true")
    ap.add_argument("--skip-lockstep", action="store_true", help="keep scale.json's lockstep part")
    ap.add_argument("--hosting", default="shared", choices=["shared", "per-vehicle"],
                    help="uvms-launch --hosting of the N > 1 runs (default shared)")
    ap.add_argument("--vehicles-per-process", type=int, default=0,
                    help="shared hosting: uvms-launch --vehicles-per-process (0 = all in one, the default)")
    ap.add_argument("--qos", default="", help="uvms-launch --qos of every run ('' = the default QoS)")
    a = ap.parse_args()
    ints = lambda s: [int(x) for x in s.split(",")]
    a.vehicles = ints(a.vehicles or ("1,4" if a.quick else "1,4,16,64"))
    a.rt_vehicles = ints(a.rt_vehicles or ("1,4" if a.quick else "1,4,16,64"))
    a.lengths = [float(x) for x in (a.lengths or ("2,20" if a.quick else "20,200,2000")).split(",")]
    a.steps = a.steps or (500 if a.quick else 2000)
    os.makedirs(a.raw, exist_ok=True)
    if not a.skip_scale:
        lock = scenario(a.scenario, os.path.join(a.raw, "scale-lockstep.json"), a.steps / 1000.0)
        rt = scenario(a.scenario, os.path.join(a.raw, "scale-realtime.json"), 0.5 if a.quick else 1.0)
        old = load(os.path.join(a.raw, "scale.json")) or {}
        res = {"steps": a.steps,
               "measured_at": time.strftime("%Y-%m-%dT%H:%M:%S+00:00", time.gmtime()),
               "lockstep": old.get("lockstep", []) if a.skip_lockstep else scale(a, lock, "lockstep"),
               "realtime_100hz": scale(a, rt, "realtime")}
        with open(os.path.join(a.raw, "scale.json"), "w") as f:
            json.dump(res, f, indent=1)
    if not a.skip_length:
        with open(os.path.join(a.raw, "length.json"), "w") as f:
            json.dump(length(a), f, indent=1)


if __name__ == "__main__":
    sys.exit(main())
