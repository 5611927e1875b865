"""Benchmarks of the CAN control loop (`make bench`): the Controller and the six simulated
drives of firmware_sim on python-can's virtual bus.

* lockstep: cycles per second of CPU time over a streamed move (bring-up excluded),
  against the floor measured just before and after each repeat: the frames the loop
  moves a cycle -- its RPDOs (six of controlword, target and torque offset, six of the
  velocity offset), a SYNC, its heartbeat, six TPDOs: 20, counted from the controller's drives -- sent
  and received on the bare virtual bus, no CANopen and no drives; the median of the
  repeats' ratios (CPU time, since both are one thread and the machine is shared: the
  wall clock would measure the neighbours);
* closed loop: the reference sweep (static plan) through the tail itself on elastic
  cables (firmware_sim.TailPlant), lockstep at 250 Hz: times faster than real time, on
  the loop's CPU time (one thread, the plant's IDA in it: the goal's figure, which the
  neighbours on a shared machine do not move) and on the wall clock, the plant's share of
  the wall time and its IDA steps a cycle;
* wall clock, the SYNC from python-can's periodic sending: 250 Hz idle and with one core
  kept busy by another process, and idle at the fastest whole rate the bus carries under a
  90 % load limit (six drives with their velocity-offset RPDOs: 399 Hz on 1 Mbit/s), with
  SCHED_FIFO when this process may have it (and 250 Hz idle without, for comparison):
  the RPDO windows missed (all drives' over all their windows, and the worst drive's),
  slots skipped, the SYNC's jitter (|interval - period|), the loop's wake-up latency and
  work, p50/p99/max, and the work's parts; against the floor measured in the same run: a loop that only sleeps to
  the same deadlines, and how often it wakes too late to leave the median cycle its work.
"""

import argparse
import cProfile
import json
import math
import os
import platform
import pstats
import statistics
import subprocess
import sys
import time

import can
import numpy as np

import usrt
from usrt.control import ActuationModule
from usrt.control.scheduling import RealtimeScheduling, check_realtime, sleep_until
from usrt.control.streaming import StreamRun
from usrt.errors import InputError


def move(module, seconds):
    """Every cable out and back by 4 mm, once a second, all six taut at 2 N."""
    t = np.linspace(0.0, seconds, int(seconds * 100) + 1)
    delta = np.zeros((len(t), 3, 2))
    delta[:] = (0.002 * (1 - np.cos(2 * np.pi * t)))[:, None, None]
    return module.setpoints(*module.resample(t, delta, np.full_like(delta, 2.0), [((1, 2, 3), (1, 2, 3))] * len(t)))


def stream(module, setpoints, realtime, channel, plant=None, priority=None, profile=None, faults_ok=False):
    run = StreamRun(module, setpoints, {"interface": "virtual", "channel": channel}, sim=True, plant=plant,
                    rt_priority=priority)
    try:
        run.bring_up()
        if profile is not None:
            profile.enable()
        cpu = time.process_time()
        report = run.run(realtime=realtime)
        report.cpu_s = time.process_time() - cpu
        if profile is not None:
            profile.disable()
        assert faults_ok or report.fault is None, report.fault
        report.plant = run.plant
        report.controller = run.controller
        return report
    finally:
        run.close()


# where the lockstep loop's time goes: cProfile's own time per function, gathered by where it lives
WHERE = (("the virtual bus (python-can)", ("can/interfaces/virtual", "can/bus.py", "can/message.py", "copy.py",
                                           "queue.py", "threading.py")),
         ("the simulated drives (firmware_sim)", ("firmware_sim/",)),
         ("the controller (usrt.control)", ("usrt/control/",)),
         ("canopen (heartbeats, EMCY)", ("canopen/",)),
         ("struct, time and the rest", ("",)))


def time_split(profile):
    """The share of each part of WHERE; a built-in's time (a lock, dict.get, struct) goes
    to the Python functions that called it, by what each call cost."""
    stats = pstats.Stats(profile)
    split = dict.fromkeys([name for name, _ in WHERE], 0.0)

    def part(path):
        path = path.replace(os.sep, "/")
        return next(name for name, parts in WHERE if any(p in path for p in parts))

    for (path, _, _), (_, _, own, _, callers) in stats.stats.items():
        if path == "~" and callers:
            for (caller, _, _), (_, _, t, _) in callers.items():
                split[part(caller)] += t
        else:
            split[part(path)] += own
    total = sum(split.values())
    return {name: v / total for name, v in split.items()}


def timer_floor(period, budget, seconds, priority):
    """A loop that only sleeps to the same absolute deadlines: how often it wakes more than
    ``budget`` s late (a real cycle would miss its window), and its latency p50/p99/max."""
    late = []
    with RealtimeScheduling(priority):
        t0 = time.monotonic()
        for n in range(1, int(seconds / period)):
            deadline = t0 + n * period
            sleep_until(deadline)
            late.append(time.monotonic() - deadline)
    late = np.array(late)
    return {"late_percent": 100 * float((late > budget).mean()),
            "latency_us": {k: 1e6 * float(np.percentile(late, q)) for k, q in (("p50", 50), ("p99", 99))} |
            {"max": 1e6 * float(late.max())}}


FAST_LIMIT = 0.90  # the bus-load limit of the fastest wall-clock run


def busy_core():
    """Another process keeping one core busy (a Python spin loop); stop it with .kill()."""
    return subprocess.Popen([sys.executable, "-c", "while True: pass"])


def wall_clock(hz, seconds, limit, priority, busy):
    module = ActuationModule().validate()
    module.can.rate_hz, module.can.bus_load_limit = hz, limit
    spinner = busy_core() if busy else None
    try:
        time.sleep(0.2 if busy else 0.0)
        r = stream(module, move(module, seconds), True, f"usrt-bench-rt-{hz:g}-{busy}-{priority}", priority=priority,
                   faults_ok=True)
        t = r.timing.summary(r.controller)
        work_p50 = t["work_us"]["p50"] * 1e-6
        floor = timer_floor(1 / hz, 1 / hz - r.timing.offset - work_p50, min(seconds, 10.0), priority)
    finally:
        if spinner is not None:
            spinner.kill()
            spinner.wait()
    windows = max(1, t["syncs"] - 1) * len(t["missed_windows"])
    return {"hz": hz, "seconds": seconds, "busy_core": busy, "rt_priority": priority, "sync_source": t["sync_source"],
            "fault": None if r.fault is None else str(r.fault),
            "cycles": t["cycles"], "syncs": t["syncs"],
            "missed_percent_all": 100 * sum(t["missed_windows"].values()) / windows,
            "missed_percent_worst_drive": max(t["missed_windows_percent"].values()),
            "skipped_slots": t["skipped_slots"], "sync_jitter_us": t["sync_jitter_us"],
            "wake_latency_us": t["wake_latency_us"], "work_us": t["work_us"], "work_p50_us": t["work_p50_us"],
            "cycle_offset_us": t["cycle_offset_us"], "timer_floor": floor, "bus_load_limit": limit}


def frames_per_cycle(controller):
    """What the lockstep loop moves a cycle: the master's frames (each drive's RPDO, its
    velocity offset's RPDO if it streams one, the SYNC, the master's heartbeat) and the
    drives' TPDOs."""
    drives = controller.drives
    return len(drives) + sum(d.velocity_msg is not None for d in drives) + 2, len(drives)


def bare_bus_cycles_per_s(frames, cycles=3000):
    """The floor: ``frames`` = (master's, drives') sent and received a cycle on the bare
    virtual bus, the master's before the drives' as in the loop."""
    master, drives = frames
    a = can.Bus(interface="virtual", channel="usrt-bench-floor")
    b = can.Bus(interface="virtual", channel="usrt-bench-floor")
    msg = can.Message(arbitration_id=0x201, data=bytes(8), is_extended_id=False)
    msg.data = bytes(8)  # immutable, as the controller and the drives send it: the bus's copy is cheap
    try:
        t0 = time.process_time()
        for _ in range(cycles):
            for _ in range(master):
                a.send(msg)
            while b.recv(0) is not None:
                pass
            for _ in range(drives):
                b.send(msg)
            while a.recv(0) is not None:
                pass
        return cycles / (time.process_time() - t0)
    finally:
        a.shutdown()
        b.shutdown()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--realtime-seconds", type=float, default=20.0, help="length of each 250 Hz wall-clock run")
    ap.add_argument("--fast-seconds", type=float, default=10.0, help="length of the fastest wall-clock run")
    ap.add_argument("--rt-priority", type=int, default=50, help="SCHED_FIFO priority of the wall-clock runs, when "
                    "permitted (default 50)")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--lockstep-only", action="store_true", help="only the lockstep loop against its floor (and "
                    "where its time goes), not the closed loop nor the wall-clock runs")
    args = ap.parse_args()
    report = {"machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"}

    module = ActuationModule().validate()
    sp = move(module, 10.0)
    warm_up = stream(module, sp, False, "usrt-bench-warm-up").controller
    frames = frames_per_cycle(warm_up)
    # the fastest wall-clock run: the fastest whole rate the bus carries, as the controller counts its load
    fastest = float(math.floor(warm_up.load.max_rate_hz(FAST_LIMIT)))
    rates, floors, ratios = [], [], []
    for k in range(args.repeats):
        before = bare_bus_cycles_per_s(frames)
        r = stream(module, sp, False, f"usrt-bench-{k}")
        floor = 0.5 * (before + bare_bus_cycles_per_s(frames))
        rates.append(r.cycles / r.cpu_s)
        floors.append(floor)
        ratios.append(rates[-1] / floor)
    lockstep = statistics.median(rates)
    profile = cProfile.Profile()
    stream(module, sp, False, "usrt-bench-profile", profile=profile)
    report["lockstep"] = {"cycles": r.cycles, "cycles_per_s_median": lockstep, "x_real_time_at_250Hz": lockstep / 250,
                          "frames_per_cycle": {"master": frames[0], "drives": frames[1]},
                          "bare_bus_cycles_per_s": statistics.median(floors),
                          "fraction_of_bare_bus": statistics.median(ratios),
                          "fraction_of_bare_bus_range": [min(ratios), max(ratios)],
                          "goal_fraction_of_bare_bus": 0.60, "time_split": time_split(profile)}

    if not args.lockstep_only:
        tail = usrt.Tail(usrt.Parameters())
        t = np.linspace(0.0, 0.5, 501)
        q = np.zeros((501, tail.nq))
        q[:, tail.n_links:] = (np.radians(15.0) * np.cos(np.pi * t / 0.5))[:, None]
        delta = np.array([tail.cable_displacements(x) for x in q])
        sol = tail.static_trajectory(delta)
        module = ActuationModule().validate()
        sweep = module.setpoints(*module.resample(t, delta, sol.T, sol.taut))
        closed, closed_wall, plant_share = [], [], []
        for k in range(args.repeats):
            r = stream(module, sweep, False, f"usrt-bench-plant-{k}", plant=dict(tail=tail))
            simulated = r.cycles / module.can.rate_hz
            closed.append(simulated / r.cpu_s)
            closed_wall.append(simulated / r.wall_s)
            plant_share.append(r.plant.wall_s / r.wall_s)
        report["closed_loop"] = {"cycles": r.cycles, "x_real_time_median": statistics.median(closed),
                                 "x_real_time_range": [min(closed), max(closed)],
                                 "x_real_time_wall_clock_median": statistics.median(closed_wall),
                                 "goal_x_real_time": 5.0,
                                 "plant_share_of_wall": statistics.median(plant_share),
                                 "plant_ida_steps_per_cycle": r.plant.plant.stats["steps"] / r.cycles,
                                 "cable_stiffness": r.plant.plant.stiffness}

        try:
            check_realtime(args.rt_priority)
            priority = args.rt_priority
        except InputError as e:
            priority = None
            report["rt_priority_refused"] = str(e)
        runs = [(250.0, args.realtime_seconds, 0.70, priority, False, 0.1),
                (250.0, args.realtime_seconds, 0.70, priority, True, 1.0),
                (fastest, args.fast_seconds, FAST_LIMIT, priority, False, 1.0)]
        if priority is not None:
            runs.append((250.0, args.realtime_seconds, 0.70, None, False, None))
        report["wall_clock"] = []
        for hz, seconds, limit, prio, busy, goal in runs:
            w = wall_clock(hz, seconds, limit, prio, busy)
            w["goal_missed_percent"] = goal
            report["wall_clock"].append(w)

    if args.json:
        print(json.dumps(report, indent=2))
        return
    print(f"CAN loop benchmarks on {report['machine']}")
    ls = report["lockstep"]
    lo, hi = ls["fraction_of_bare_bus_range"]
    print(f"  lockstep, six drives: {ls['cycles_per_s_median']:.0f} cycles per CPU second, median of {args.repeats} "
          f"({ls['x_real_time_at_250Hz']:.1f}x real time at 250 Hz); the bare virtual bus moving the same "
          f"{sum(frames)} frames ({frames[0]} from the master, RPDOs, SYNC and heartbeat, {frames[1]} TPDOs): "
          f"{ls['bare_bus_cycles_per_s']:.0f}; the loop runs at {100 * ls['fraction_of_bare_bus']:.0f} % of it "
          f"(repeats {100 * lo:.0f}-{100 * hi:.0f} %; goal >= {100 * ls['goal_fraction_of_bare_bus']:.0f} %)")
    split = ", ".join(f"{name} {100 * v:.0f} %" for name, v in ls["time_split"].items())
    print(f"    {1e6 / ls['cycles_per_s_median']:.0f} us a cycle against {1e6 / ls['bare_bus_cycles_per_s']:.0f} us; "
          f"where the lockstep loop's time goes (cProfile, own time): {split}")
    if args.lockstep_only:
        return
    cl = report["closed_loop"]
    lo, hi = cl["x_real_time_range"]
    print(f"  closed loop through the plant (reference sweep, {cl['cycles']} cycles at 250 Hz, cables "
          f"{cl['cable_stiffness']:g} N/m): {cl['x_real_time_median']:.1f}x real time on the loop's CPU time, median of "
          f"{args.repeats} (repeats {lo:.1f}-{hi:.1f}x; goal >= {cl['goal_x_real_time']:g}x), "
          f"{cl['x_real_time_wall_clock_median']:.1f}x on the wall clock; the plant takes "
          f"{100 * cl['plant_share_of_wall']:.0f} % of it, {cl['plant_ida_steps_per_cycle']:.1f} IDA steps a cycle")
    if "rt_priority_refused" in report:
        print(f"  SCHED_FIFO refused ({report['rt_priority_refused']}): the wall-clock runs are without it")
    for w in report["wall_clock"]:
        j, lat, work, floor = w["sync_jitter_us"], w["wake_latency_us"], w["work_us"], w["timer_floor"]
        parts = ", ".join(f"{k} {v:.0f}" for k, v in w["work_p50_us"].items())
        goal = f" (goal <= {w['goal_missed_percent']:g} %)" if w["goal_missed_percent"] is not None else ""
        print(f"  wall clock {w['hz']:g} Hz{', one core busy' if w['busy_core'] else ', idle'}, "
              f"{'SCHED_FIFO ' + str(w['rt_priority']) if w['rt_priority'] else 'no SCHED_FIFO'}, {w['syncs']} SYNCs "
              f"({w['sync_source']}): missed windows {w['missed_percent_all']:.3f} % of all, "
              f"{w['missed_percent_worst_drive']:.3f} % for the worst drive{goal}; {w['skipped_slots']} slots skipped"
              + (f"; the run stopped: {w['fault']}" if w["fault"] else ""))
        print(f"    SYNC jitter p50 {j['p50']:.0f} p99 {j['p99']:.0f} max {j['max']:.0f} us; wake-up latency p50 "
              f"{lat['p50']:.0f} p99 {lat['p99']:.0f} max {lat['max']:.0f} us; work p50 {work['p50']:.0f} p99 "
              f"{work['p99']:.0f} us ({parts}); the bare sleep loop wakes too late "
              f"{floor['late_percent']:.3f} % (latency p50 {floor['latency_us']['p50']:.0f} p99 "
              f"{floor['latency_us']['p99']:.0f} max {floor['latency_us']['max']:.0f} us)")


if __name__ == "__main__":
    main()
