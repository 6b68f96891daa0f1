#!/usr/bin/python3
"""Turns the raw outputs of tools/bench into bench-results.json and the generated table of
docs/performance.md (between <!-- bench:begin --> and <!-- bench:end -->). Medians only.
Called by tools/bench; reads only files, so it can be rerun on a kept bench-raw folder:
  tools/bench_report.py --raw build/bench-raw --root . --command "tools/bench"
"""
import argparse
import datetime
import json
import os
import platform
import re
import sys
import tempfile

BEGIN = "<!-- bench:begin -->"
END = "<!-- bench:end -->"

# The aims (docs/performance.md says where they come from).
AIM_CONTROL_STEP_NS = 2000.0
AIM_FUZZY_SPEEDUP = 20.0
AIM_INPROCESS_RT = 1000.0
AIM_LOCKSTEP_VS_RTT = 2.5       # three hops over SHM, each less than a whole round trip
AIM_REALTIME_P50_VS_RTT = 2.0
AIM_LATE_OR_MISSING = 0.001     # realtime, default scheduler: steps without an on-time command
AIM_SCALE_VS_N1 = 1.0           # lockstep cost per vehicle-step: batching makes N cheaper
AIM_LARGEST_N_100HZ = 64


def write_atomic(path, text):
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", dir=d)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def gbench_medians(raw):
    """name -> median aggregate entry, over every Google Benchmark JSON in raw."""
    out = {}
    for fn in sorted(os.listdir(raw)):
        if not (fn.startswith("uvms_bench_") and fn.endswith(".json")):
            continue
        doc = load_json(os.path.join(raw, fn))
        if not doc:
            continue
        for b in doc.get("benchmarks", []):
            if b.get("aggregate_name") == "median":
                name = b["run_name"]
                if name.endswith("/real_time"):  # UseRealTime() adds this suffix
                    name = name[: -len("/real_time")]
                out[name] = b
    return out


def to_ns(entry, field):
    scale = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}[entry.get("time_unit", "ns")]
    return entry[field] * scale


def machine():
    model = None
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"nproc": os.cpu_count(), "cpu_model": model, "kernel": platform.release()}


def transport(raw):
    out = {"shm": None, "udp": None}
    try:
        with open(os.path.join(raw, "transport.jsonl")) as f:
            for line in f:
                line = line.strip()
                if not line.startswith("{"):
                    continue
                j = json.loads(line)
                if j.get("bench") == "transport" and j.get("transport") in out:
                    out[j["transport"]] = {"p50": j["p50_us"], "p99": j["p99_us"],
                                           "max": j["max_us"], "samples": j["samples"],
                                           "timeouts": j["timeouts"]}
    except OSError:
        pass
    return out


def transport_zero_copy(raw):
    """The SHM ping-pong with data sharing requested, without and with a loaned ping."""
    out = {"data_sharing": None, "data_sharing_loaned_ping": None, "ping_type_keyed": None}
    try:
        with open(os.path.join(raw, "transport-zerocopy.jsonl")) as f:
            for line in f:
                if not line.strip().startswith("{"):
                    continue
                j = json.loads(line)
                key = "data_sharing_loaned_ping" if j.get("ping_loaned") else "data_sharing"
                out[key] = {"p50": j["p50_us"], "p99": j["p99_us"], "max": j["max_us"]}
                out["ping_type_keyed"] = j.get("ping_type_keyed")
    except OSError:
        pass
    return out


def plant_stats(raw, run):
    return load_json(os.path.join(raw, run, "stats", "plant.stats.json"))


def wakeup_floor(raw, name):
    """uvms_bench_wakeup's JSON line run beside a realtime run (tools/bench), or None."""
    try:
        with open(os.path.join(raw, name + ".json")) as f:
            j = json.loads(f.readline())
    except (OSError, ValueError):
        return None
    ticks = j.get("ticks") or 0
    return {"scheduler": j.get("scheduler"), "ticks": ticks,
            "whole_period_late": j.get("whole_period_late"),
            "whole_period_late_fraction": ratio(j.get("whole_period_late"), ticks),
            "late_us": {"p50": j.get("late_p50_us"), "p99": j.get("late_p99_us"), "max": j.get("late_max_us")}}


def step_p50_us(raw, run, service):
    """A service's step including its DDS writes (join compute_us p50) in a run, or None."""
    st = load_json(os.path.join(raw, run, "stats", service + ".stats.json")) or {}
    return ((st.get("join") or {}).get("compute_us") or {}).get("p50_us")


def ratio(a, b):
    return None if a is None or b is None or b == 0 else a / b


def pct(v):
    return None if v is None else 100.0 * v


def fmt(v, unit=""):
    if v is None:
        return "n/a"
    if isinstance(v, int):
        s = str(v)
    elif abs(v) >= 100:
        s = f"{v:.0f}"
    elif v != 0 and abs(v) < 0.01:
        s = f"{v:.2e}"
    else:
        s = f"{v:.3g}"
    return s + unit


def scale_spread(scale):
    """Largest cost per vehicle-step over N, relative to N = 1."""
    measured = [r for r in scale or [] if r["us_per_vehicle_step"] is not None]
    base = next((r["us_per_vehicle_step"] for r in measured if r["vehicles"] == 1), None)
    if not base or len(measured) < 2:
        return None
    return max(r["us_per_vehicle_step"] for r in measured) / base


def scale_largest(scale):
    """Cost per vehicle-step of the largest N measured, relative to N = 1."""
    measured = [r for r in scale or [] if r["us_per_vehicle_step"] is not None]
    base = next((r["us_per_vehicle_step"] for r in measured if r["vehicles"] == 1), None)
    if not base or len(measured) < 2:
        return None
    return max(measured, key=lambda r: r["vehicles"])["us_per_vehicle_step"] / base


def verdict(ok):
    return "n/a" if ok is None else ("met" if ok else "MISSED")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--raw", required=True)
    ap.add_argument("--root", required=True)
    ap.add_argument("--command", default="tools/bench")
    ap.add_argument("--quick", default="0")
    ap.add_argument("--load-start", default=None)
    ap.add_argument("--load-end", default=None)
    a = ap.parse_args()
    quick = a.quick == "1"
    notes = []

    med = gbench_medians(a.raw)

    def cpu_ns(name):
        return to_ns(med[name], "cpu_time") if name in med else None

    def wall_ns(name):
        return to_ns(med[name], "real_time") if name in med else None

    names = {"plant_step": "BM_PlantRk4Step", "mpc": "BM_MpcLaw",
             "estimator": "BM_EstimatorUpdate", "fuzzy": "BM_FuzzyExact",
             "fuzzy_compensator_4axes": "BM_FuzzyCompensator",
             "fuzzylite_res100": "BM_Fuzzylite/100", "fuzzylite_res1000": "BM_Fuzzylite/1000",
             "compensator_step": "BM_CompensatorStep", "control_step": "BM_ControlStep"}
    compute = {k: cpu_ns(v) for k, v in names.items()}
    compute_wall = {k: wall_ns(v) for k, v in names.items()}
    for k, v in names.items():
        if compute[k] is None:
            notes.append(f"{v} missing from the benchmark output")
    fl_err = med.get("BM_Fuzzylite/100", {}).get("max_abs_err")

    scen = med.get("BM_PaperScenarioInProcess")
    rt_inprocess = scen.get("real_time_factor") if scen else None
    # The counter is per wall second; per CPU second says what an idle core would give.
    rt_inprocess_cpu = (rt_inprocess * scen["real_time"] / scen["cpu_time"]
                        if rt_inprocess and scen.get("cpu_time") else None)
    if rt_inprocess is None:
        notes.append("BM_PaperScenarioInProcess missing: no in-process real-time factor")

    rtt = transport(a.raw)
    if rtt["shm"] is None and rtt["udp"] is None:
        notes.append("no transport figures (uvms_bench_transport absent or failed; needs the DDS build)")

    # Distributed loop (uvms-launch run; see tools/bench).
    lockstep = {"mpc": None, "rmpf": None}
    rt_distributed = None
    latency = {"p50": None, "p99": None, "max": None}
    deadline_misses = None
    late_or_missing = None
    fifo = None  # the realtime run with --rt-priority 20
    floor = {"default": wakeup_floor(a.raw, "wakeup-default"), "fifo21": wakeup_floor(a.raw, "wakeup-fifo21")}
    step_write = {s_: step_p50_us(a.raw, "realtime-rmpf", s_) for s_ in ("fuzzy", "mpc")}
    loop_source = None
    if os.path.exists(os.path.join(a.raw, "uvms-launch-help.txt")) and \
            not os.path.exists(os.path.join(a.raw, "no-distributed")):
        loop_source = "uvms-launch run; stats/plant.stats.json of each run"
        lock_scn = load_json(os.path.join(a.raw, "lockstep.json")) or {}
        dt_us = 1e6 * lock_scn.get("dt", 0.001)
        for mode in ("mpc", "rmpf"):
            st = plant_stats(a.raw, f"lockstep-{mode}")
            step = (st or {}).get("step_time") or {}
            if st and st.get("completed") and step.get("p50_us") is not None:
                lockstep[mode] = step["p50_us"]
            else:
                notes.append(f"lockstep {mode}: no completed run with step_time "
                             f"(see build dir bench-raw/lockstep-{mode}.log)")
        if lockstep["rmpf"]:
            rt_distributed = dt_us / lockstep["rmpf"]
        st = plant_stats(a.raw, "realtime-rmpf")
        lat = (st or {}).get("latency_state_to_command") or {}
        if st and lat.get("p50_us") is not None:
            latency = {"p50": lat["p50_us"], "p99": lat["p99_us"], "max": lat["max_us"]}
            deadline_misses = st.get("deadline_misses")
            late_or_missing = st.get("missing", 0) / max(1, st.get("steps", 1))
            if not st.get("completed"):
                notes.append("realtime run did not complete its scenario")
        else:
            notes.append("realtime: no latency_state_to_command in the plant stats "
                         "(see build dir bench-raw/realtime-rmpf.log)")
        st = plant_stats(a.raw, "realtime-rmpf-fifo20")
        lat = (st or {}).get("latency_state_to_command") or {}
        if st and lat.get("p50_us") is not None:
            try:
                with open(os.path.join(a.raw, "realtime-rmpf-fifo20", "logs", "plant.log")) as f:
                    applied = "scheduling: SCHED_FIFO 20" in f.read()
            except OSError:
                applied = None
            fifo = {"latency_us": {"p50": lat["p50_us"], "p99": lat["p99_us"], "max": lat["max_us"]},
                    "deadline_misses": st.get("deadline_misses"),
                    "late_or_missing_fraction": st.get("missing", 0) / max(1, st.get("steps", 1)),
                    "sched_fifo_applied": applied}
            if applied is False:
                notes.append("realtime --rt-priority 20: SCHED_FIFO was not permitted, the run "
                             "used the default scheduler")
        else:
            notes.append("realtime --rt-priority 20: no latency_state_to_command in the plant "
                         "stats (see build dir bench-raw/realtime-rmpf-fifo20.log)")
    else:
        notes.append("distributed loop not measured: uvms-launch and the six services were "
                     "not all in the build's bin/")

    # Scale and length (tools/bench_scale.py).
    scale_raw = load_json(os.path.join(a.raw, "scale.json"))
    scale = None
    scale_rt = None
    scale_detail = None
    max_n_100hz = None
    cores_needed_100hz = None
    if scale_raw:
        # Every N tried, a failed or skipped one with null figures and the reason: the curve
        # says where it stops.
        scale = [{"vehicles": r["vehicles"], "us_per_vehicle_step": r.get("us_per_vehicle_step"),
                  "cpu_us_per_vehicle_step": r.get("cpu_us_per_vehicle_step"),
                  "hosting": r.get("hosting"), "vehicles_per_process": r.get("vehicles_per_process"),
                  "processes": r.get("processes"), "profile": r.get("profile"),
                  "note": r.get("reason")}
                 for r in scale_raw.get("lockstep", [])]
        for r in scale_raw.get("lockstep", []):
            if r.get("us_per_vehicle_step") is None:
                notes.append(f"scale lockstep N={r['vehicles']}: not measured ({r.get('reason')})")
        scale_rt = [{"vehicles": r["vehicles"], "holds_100hz": r.get("holds_100hz"),
                     "deadline_misses": r.get("deadline_misses"),
                     "late_or_missing_fraction_worst": r.get("late_or_missing_fraction_worst"),
                     "latency_p50_us_median": r.get("latency_p50_us_median")}
                    for r in scale_raw.get("realtime_100hz", []) if r.get("run")]
        held = [r["vehicles"] for r in scale_rt if r.get("holds_100hz")]
        # The largest N of an unbroken run of successes from the smallest N.
        for r in scale_rt:
            if not r.get("holds_100hz"):
                break
            max_n_100hz = r["vehicles"]
        if held and max_n_100hz is None:
            notes.append("100 Hz: the smallest N tried did not hold")
        scale_detail = scale_raw
        n64 = next((r for r in scale_raw.get("lockstep", []) if r["vehicles"] == AIM_LARGEST_N_100HZ), None)
        if n64 and n64.get("cpu_us_per_vehicle_step"):
            # The work of a vehicle-step is the same in both clocks: at the lockstep cost, the
            # CPU the fleet needs at 100 Hz, against the cores there are.
            cores_needed_100hz = n64["cpu_us_per_vehicle_step"] * AIM_LARGEST_N_100HZ * 100 / 1e6
    else:
        notes.append("scale not measured (tools/bench_scale.py did not run or failed)")
    length = load_json(os.path.join(a.raw, "length.json"))

    shm_p50 = (rtt["shm"] or {}).get("p50")
    results = {
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "command": a.command,
        "quick": quick,
        "machine": dict(machine(), load_average_start=a.load_start, load_average_end=a.load_end,
                        note="shared 2-core machine: a high load at the start means other "
                             "work ran beside the benchmark (noisy wall-clock figures; the "
                             "CPU-time medians are the steadier ones); the scale ladder's "
                             "own runs raise the load at the end"),
        "statistic": "median (Google Benchmark: CPU time of 5 repetitions; transport and "
                     "loop: p50/p99/max of the samples)",
        "compute_ns": {k: compute[k] for k in ("plant_step", "mpc", "estimator", "fuzzy",
                                               "fuzzylite_res100", "control_step")},
        "compute_ns_extra": {k: compute[k] for k in ("fuzzy_compensator_4axes",
                                                     "fuzzylite_res1000", "compensator_step")},
        "compute_wall_ns": compute_wall,
        "fuzzylite_res100_max_abs_err": fl_err,
        "transport_rtt_us": {"shm": rtt["shm"], "udp": rtt["udp"]},
        "transport_zero_copy_rtt_us": transport_zero_copy(a.raw),
        "loop": {"source": loop_source,
                 "lockstep_step_us": lockstep,
                 "realtime_latency_us": latency,
                 "realtime_rate_hz": 1000 if latency["p50"] is not None else None,
                 "deadline_misses": deadline_misses,
                 "late_or_missing_fraction": late_or_missing,
                 "realtime_fifo20": fifo,
                 "realtime_step_with_writes_p50_us": step_write,
                 "wakeup_floor": floor},
        "rt_factor": {"inprocess": rt_inprocess, "inprocess_per_cpu_second": rt_inprocess_cpu,
                      "distributed": rt_distributed},
        "scale": scale,
        "scale_realtime_100hz": {"largest_vehicles_held": max_n_100hz, "runs": scale_rt,
                                 "cpu_cores_needed_at_lockstep_cost": cores_needed_100hz},
        "scale_detail": scale_detail,
        "length": length,
        "ratios": {
            "fuzzy_speedup_vs_fuzzylite_res100": ratio(compute["fuzzylite_res100"],
                                                       compute["fuzzy"]),
            "control_step_vs_aim": ratio(compute["control_step"], AIM_CONTROL_STEP_NS),
            "inprocess_rt_vs_aim": ratio(rt_inprocess, AIM_INPROCESS_RT),
            "lockstep_rmpf_vs_shm_rtt": ratio(lockstep["rmpf"], shm_p50),
            "realtime_p50_vs_shm_rtt": ratio(latency["p50"], shm_p50),
            "realtime_fifo20_p50_vs_shm_rtt": ratio(fifo["latency_us"]["p50"] if fifo else None,
                                                    shm_p50),
            "scale_cost_max_vs_n1": scale_spread(scale),
            "scale_cost_largest_n_vs_n1": scale_largest(scale),
        },
        "notes": notes,
    }
    root = a.root
    write_atomic(os.path.join(root, "bench-results.json"), json.dumps(results, indent=2) + "\n")
    update_doc(os.path.join(root, "docs", "performance.md"), results)
    print(json.dumps({"compute_ns": results["compute_ns"], "rt_factor": results["rt_factor"],
                      "transport_rtt_us": results["transport_rtt_us"], "loop": results["loop"],
                      "ratios": results["ratios"], "notes": notes}, indent=1))


def floor_row(label, f):
    """The wake-up floor as a table row: whole-period-late ticks and wake lateness."""
    if not f:
        return (label + ": late ticks; lateness p50/p99/max", "not measured", "-", "-")
    lat = f["late_us"]
    return (label + ": late ticks; lateness p50/p99/max",
            f"{fmt(pct(f['whole_period_late_fraction']), ' %')} ({f['whole_period_late']}); "
            f"{fmt(lat['p50'])} / {fmt(lat['p99'])} / {fmt(lat['max'])} us", "-", "-")


def update_doc(path, r):
    c = r["compute_ns"]
    x = r["compute_ns_extra"]
    rq = r["ratios"]
    loop = r["loop"]
    shm = r["transport_rtt_us"]["shm"] or {}
    udp = r["transport_rtt_us"]["udp"] or {}
    lat = loop["realtime_latency_us"]

    def le(v, aim):
        return None if v is None else v <= aim

    def ge(v, aim):
        return None if v is None else v >= aim

    fl_err = r["fuzzylite_res100_max_abs_err"]
    rows = [
        ("plant RK4 step (true plant)", fmt(c["plant_step"], " ns"), "-", "-"),
        ("MPC law", fmt(c["mpc"], " ns"), "-", "-"),
        ("estimator update", fmt(c["estimator"], " ns"), "-", "-"),
        ("fuzzy engine, one evaluation (exact)", fmt(c["fuzzy"], " ns"), "-", "-"),
        ("fuzzy compensator, 4 axes", fmt(x["fuzzy_compensator_4axes"], " ns"), "-", "-"),
        ("fuzzylite 6, centroid resolution 100", fmt(c["fuzzylite_res100"], " ns"),
         "-", f"max abs error {fmt(fl_err)}"),
        ("speed-up of ours over fuzzylite res 100",
         fmt(rq["fuzzy_speedup_vs_fuzzylite_res100"], "x"), f">= {AIM_FUZZY_SPEEDUP:g}x",
         verdict(ge(rq["fuzzy_speedup_vs_fuzzylite_res100"], AIM_FUZZY_SPEEDUP))),
        ("whole control step (Controller::step, RMPF)", fmt(c["control_step"], " ns"),
         f"<= {AIM_CONTROL_STEP_NS:g} ns", verdict(le(c["control_step"], AIM_CONTROL_STEP_NS))),
        ("in-process 20 s paper scenario (wall clock)", fmt(r["rt_factor"]["inprocess"], "x real time"),
         f">= {AIM_INPROCESS_RT:g}x", verdict(ge(r["rt_factor"]["inprocess"], AIM_INPROCESS_RT))),
        ("DDS round trip, SHM (p50 / p99 / max)",
         f"{fmt(shm.get('p50'))} / {fmt(shm.get('p99'))} / {fmt(shm.get('max'))}" + (" us" if shm else ""), "-", "-"),
        ("DDS round trip, UDP (p50 / p99 / max)",
         f"{fmt(udp.get('p50'))} / {fmt(udp.get('p99'))} / {fmt(udp.get('max'))}" + (" us" if udp else ""), "-", "-"),
    ]
    zc = r.get("transport_zero_copy_rtt_us") or {}
    if zc.get("data_sharing"):
        keyed = zc.get("ping_type_keyed")
        rows.insert(len(rows) - 1, ("same, data sharing asked / and ping loaned (p50 / p99)",
                     " ; ".join(f"{fmt(v['p50'])} / {fmt(v['p99'])}" for v in
                                (zc["data_sharing"], zc.get("data_sharing_loaned_ping") or {"p50": None, "p99": None})) + " us",
                     "-", "keyed: SHM kept" if keyed else "-"))
    rows += [
        ("distributed lockstep step, MPC", fmt(loop["lockstep_step_us"]["mpc"], " us"), "-", "-"),
        ("distributed lockstep step, RMPF", fmt(loop["lockstep_step_us"]["rmpf"], " us"),
         f"<= {AIM_LOCKSTEP_VS_RTT:g}x SHM RTT p50",
         verdict(le(rq["lockstep_rmpf_vs_shm_rtt"], AIM_LOCKSTEP_VS_RTT)) +
         (f" ({fmt(rq['lockstep_rmpf_vs_shm_rtt'])}x)" if rq["lockstep_rmpf_vs_shm_rtt"] else "")),
        ("distributed realtime 1 kHz, state->command latency (p50 / p99 / max)",
         f"{fmt(lat['p50'])} / {fmt(lat['p99'])} / {fmt(lat['max'])}" + (" us" if lat["p50"] is not None else ""),
         f"p50 <= {AIM_REALTIME_P50_VS_RTT:g}x SHM RTT p50",
         verdict(le(rq["realtime_p50_vs_shm_rtt"], AIM_REALTIME_P50_VS_RTT)) +
         (f" ({fmt(rq['realtime_p50_vs_shm_rtt'])}x)" if rq["realtime_p50_vs_shm_rtt"] else "")),
        ("same, fuzzy / mpc step with its DDS writes (p50)",
         " / ".join(fmt(v) for v in (loop.get("realtime_step_with_writes_p50_us") or {}).values()) + " us",
         "-", "-"),
        ("deadline misses in the realtime run (default scheduler)", fmt(loop["deadline_misses"]), "-", "-"),
        ("late or missing commands, realtime run (default scheduler)",
         fmt(pct(loop.get("late_or_missing_fraction")), " %"), f"<= {100 * AIM_LATE_OR_MISSING:g} %",
         verdict(le(loop.get("late_or_missing_fraction"), AIM_LATE_OR_MISSING))),
        floor_row("bare 1 kHz thread beside it", (loop.get("wakeup_floor") or {}).get("default")),
    ]
    fifo = loop.get("realtime_fifo20")
    flat = (fifo or {}).get("latency_us") or {"p50": None, "p99": None, "max": None}
    fifo_label = "" if not fifo or fifo.get("sched_fifo_applied") is not False else \
        " (SCHED_FIFO not permitted: default scheduler)"
    fifo_misses = (fifo or {}).get("deadline_misses")
    rows += [
        ("same with --rt-priority 20, latency (p50 / p99 / max)" + fifo_label,
         f"{fmt(flat['p50'])} / {fmt(flat['p99'])} / {fmt(flat['max'])}" + (" us" if flat["p50"] is not None else ""),
         f"p50 <= {AIM_REALTIME_P50_VS_RTT:g}x SHM RTT p50",
         verdict(le(rq.get("realtime_fifo20_p50_vs_shm_rtt"), AIM_REALTIME_P50_VS_RTT)) +
         (f" ({fmt(rq['realtime_fifo20_p50_vs_shm_rtt'])}x)" if rq.get("realtime_fifo20_p50_vs_shm_rtt") else "")),
        ("same with --rt-priority 20, deadline misses" + fifo_label, fmt(fifo_misses), "0",
         verdict(None if fifo_misses is None else fifo_misses == 0)),
        ("same with --rt-priority 20, late or missing commands" + fifo_label,
         fmt(pct((fifo or {}).get("late_or_missing_fraction")), " %"), "-", "-"),
        floor_row("same, the thread at SCHED_FIFO 21",
                  (loop.get("wakeup_floor") or {}).get("fifo21")),
    ]
    base = next((x["us_per_vehicle_step"] for x in r["scale"] or [] if x["vehicles"] == 1), None)
    for s_ in r["scale"] or []:
        v = s_["us_per_vehicle_step"]
        rel = ratio(v, base)
        how = ""
        prof = f", {s_['profile']}" if s_.get("profile") else ""
        if s_.get("hosting") == "shared":
            how = f" ({s_.get('vehicles_per_process')} per process{prof})"
        elif s_.get("hosting") == "per-vehicle":
            how = f" (per-vehicle hosting, {s_.get('processes')} processes{prof})"
        elif s_.get("profile"):
            how = f" ({s_.get('profile')})"
        rows.append((f"lockstep N = {s_['vehicles']}{how}: wall / CPU per vehicle-step",
                     f"{fmt(v)} / {fmt(s_['cpu_us_per_vehicle_step'])} us" if v is not None
                     else "not measured (see notes)",
                     f"<= {AIM_SCALE_VS_N1:g}x N = 1" if s_["vehicles"] != 1 else "-",
                     "-" if s_["vehicles"] == 1 else
                     (verdict(le(rel, AIM_SCALE_VS_N1)) + (f" ({fmt(rel)}x)" if rel is not None else ""))))
    s100 = r["scale_realtime_100hz"]
    if s100 and s100["runs"]:
        tried = ", ".join(f"{x['vehicles']}{'' if x['holds_100hz'] else ' (no)'}" for x in s100["runs"])
        rows.append(("largest N holding 100 Hz real time (N tried)",
                     f"{fmt(s100['largest_vehicles_held'])} ({tried})", f">= {AIM_LARGEST_N_100HZ}",
                     verdict(ge(s100["largest_vehicles_held"], AIM_LARGEST_N_100HZ))))
    if (s100 or {}).get("cpu_cores_needed_at_lockstep_cost") is not None:
        rows.append((f"CPU {AIM_LARGEST_N_100HZ} vehicles need at 100 Hz (lockstep CPU per vehicle-step)",
                     f"{fmt(s100['cpu_cores_needed_at_lockstep_cost'])} cores of {r['machine']['nproc']}",
                     "-", "-"))
    # One row per mode: its simulated lengths side by side, so linear wall and flat RSS show.
    modes = []
    for l_ in r["length"] or []:
        if l_["mode"] not in modes:
            modes.append(l_["mode"])
    for mode in modes:
        ls = [l_ for l_ in r["length"] if l_["mode"] == mode]
        rows.append((f"{mode}, {' / '.join(format(l_['simulated_s'], 'g') for l_ in ls)} s simulated: wall; peak RSS",
                     " / ".join(fmt(l_["wall_s"]) for l_ in ls) + " s; " +
                     " / ".join(fmt((l_["peak_rss_kb"] or 0) / 1024.0) for l_ in ls) + " MiB",
                     "linear wall, flat RSS", "-"))
    m = r["machine"]
    lines = [BEGIN,
             f"Generated by `{r['command']}` on {r['date']}"
             f"{' (QUICK run: fewer repetitions, shorter runs)' if r['quick'] else ''}; "
             f"{m['nproc']} x {m['cpu_model']}, kernel {m['kernel']}, load average "
             f"{m['load_average_start']} at the start, {m['load_average_end']} at the end.",
             "Compute rows: CPU-time medians; full data `bench-results.json`."
             + (f" Scale rows: `tools/bench_scale.py` at "
                f"{r['scale_detail']['measured_at']}." if (r.get("scale_detail") or {}).get("measured_at") else ""),
             "",
             "| measurement | median | aim | verdict |",
             "| --- | --- | --- | --- |"]
    lines += [f"| {a} | {b} | {c_} | {d} |" for a, b, c_, d in rows]
    if r["notes"]:
        lines += ["", "Notes from this run:"] + [f"- {n}" for n in r["notes"]]
    lines.append(END)
    block = "\n".join(lines)
    try:
        with open(path) as f:
            text = f.read()
    except OSError:
        text = f"# Performance\n\n{BEGIN}\n{END}\n"
    pat = re.compile(re.escape(BEGIN) + r".*?" + re.escape(END), re.S)
    if not pat.search(text):
        text = text.rstrip("\n") + f"\n\n{BEGIN}\n{END}\n"
    text = pat.sub(lambda _: block, text, count=1)
    write_atomic(path, text)


if __name__ == "__main__":
    sys.exit(main())
