"""Benchmarks of the CAN control loop (`make bench`): the Controller and the six simulated
drives of firmware_sim on python-can's virtual bus.

* lockstep: cycles per second over a streamed move (bring-up excluded), median of
  repeats, against the floor measured in the same run: the same 13 frames a cycle (six
  RPDOs, a SYNC, six TPDOs) sent and received on the bare virtual bus, no CANopen and no
  drives;
* closed loop: the reference sweep (static plan) through the tail itself on elastic
  cables (firmware_sim.TailPlant), lockstep at 250 Hz: times faster than real time, the
  plant's share of the wall time and its IDA steps a cycle;
* wall clock: 250 Hz for 30 s (and 500 Hz, which needs the bus-load limit raised to 90 %:
  six drives at 500 Hz load 1 Mbit/s to 84 %): late cycles (started half a period or more
  after their slot), skipped slots, and the SYNC's cycle jitter (|interval - period|),
  p50/p99/max.
"""

import argparse
import json
import os
import platform
import statistics
import time

import can
import numpy as np

import usrt
from usrt.control import ActuationModule
from usrt.control.streaming import StreamRun


def move(module, seconds):
    """Every cable out and back by 4 mm, once a second, all six taut at 2 N."""
    t = np.linspace(0.0, seconds, int(seconds * 100) + 1)
    delta = np.zeros((len(t), 3, 2))
    delta[:] = (0.002 * (1 - np.cos(2 * np.pi * t)))[:, None, None]
    return module.setpoints(*module.resample(t, delta, np.full_like(delta, 2.0), [((1, 2, 3), (1, 2, 3))] * len(t)))


def stream(module, setpoints, realtime, channel, plant=None):
    run = StreamRun(module, setpoints, {"interface": "virtual", "channel": channel}, sim=True, plant=plant)
    try:
        run.bring_up()
        report = run.run(realtime=realtime)
        assert report.fault is None, report.fault
        report.plant = run.plant
        return report
    finally:
        run.close()


def bare_bus_cycles_per_s(cycles=3000):
    a = can.Bus(interface="virtual", channel="usrt-bench-floor")
    b = can.Bus(interface="virtual", channel="usrt-bench-floor")
    msg = can.Message(arbitration_id=0x201, data=bytes(8), is_extended_id=False)
    msg.data = bytes(8)  # immutable, as the controller and the drives send it: the bus's copy is cheap
    try:
        t0 = time.perf_counter()
        for _ in range(cycles):
            for _ in range(7):
                a.send(msg)
            while b.recv(0) is not None:
                pass
            for _ in range(6):
                b.send(msg)
            while a.recv(0) is not None:
                pass
        return cycles / (time.perf_counter() - t0)
    finally:
        a.shutdown()
        b.shutdown()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--realtime-seconds", type=float, default=30.0, help="length of the 250 Hz wall-clock run")
    ap.add_argument("--fast-seconds", type=float, default=10.0, help="length of the 500 Hz wall-clock run")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    report = {"machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"}

    module = ActuationModule().validate()
    sp = move(module, 10.0)
    rates = []
    for k in range(args.repeats):
        r = stream(module, sp, False, f"usrt-bench-{k}")
        rates.append(r.cycles / r.wall_s)
    floor = statistics.median(bare_bus_cycles_per_s() for _ in range(3))
    lockstep = statistics.median(rates)
    report["lockstep"] = {"cycles": r.cycles, "cycles_per_s_median": lockstep, "x_real_time_at_250Hz": lockstep / 250,
                          "bare_bus_cycles_per_s": floor, "fraction_of_bare_bus": lockstep / floor}

    tail = usrt.Tail(usrt.Parameters())
    t = np.linspace(0.0, 0.5, 501)
    q = np.zeros((501, tail.nq))
    q[:, tail.n_links:] = (np.radians(15.0) * np.cos(np.pi * t / 0.5))[:, None]
    delta = np.array([tail.cable_displacements(x) for x in q])
    sol = tail.static_trajectory(delta)
    module = ActuationModule().validate()
    sweep = module.setpoints(*module.resample(t, delta, sol.T, sol.taut))
    closed, plant_share = [], []
    for k in range(args.repeats):
        r = stream(module, sweep, False, f"usrt-bench-plant-{k}", plant=dict(tail=tail))
        closed.append(r.cycles * (1 / module.can.rate_hz) / r.wall_s)
        plant_share.append(r.plant.wall_s / r.wall_s)
    report["closed_loop"] = {"cycles": r.cycles, "x_real_time_median": statistics.median(closed),
                             "plant_share_of_wall": statistics.median(plant_share),
                             "plant_ida_steps_per_cycle": r.plant.plant.stats["steps"] / r.cycles,
                             "cable_stiffness": r.plant.plant.stiffness}

    for hz, seconds, limit in ((250.0, args.realtime_seconds, 0.70), (500.0, args.fast_seconds, 0.90)):
        module = ActuationModule().validate()
        module.can.rate_hz, module.can.bus_load_limit = hz, limit
        r = stream(module, move(module, seconds), True, f"usrt-bench-rt-{hz:g}")
        jitter = r.jitter_s()
        report[f"wall_clock_{hz:g}Hz"] = {
            "cycles": r.cycles, "seconds": r.wall_s, "late_cycles": r.late_cycles,
            "late_percent": 100 * r.late_cycles / r.cycles, "skipped_slots": r.skipped_slots,
            "jitter_us": {"p50": 1e6 * float(np.percentile(jitter, 50)), "p99": 1e6 * float(np.percentile(jitter, 99)),
                          "max": 1e6 * float(jitter.max())}, "bus_load_limit": limit}

    if args.json:
        print(json.dumps(report, indent=2))
        return
    print(f"CAN loop benchmarks on {report['machine']}")
    ls = report["lockstep"]
    print(f"  lockstep, six drives: {ls['cycles_per_s_median']:.0f} cycles/s median of {args.repeats} "
          f"({ls['x_real_time_at_250Hz']:.1f}x real time at 250 Hz); the bare virtual bus moving the same 13 frames: "
          f"{ls['bare_bus_cycles_per_s']:.0f} cycles/s (the loop runs at {100 * ls['fraction_of_bare_bus']:.0f} % of it)")
    cl = report["closed_loop"]
    print(f"  closed loop through the plant (reference sweep, {cl['cycles']} cycles at 250 Hz, cables "
          f"{cl['cable_stiffness']:g} N/m): {cl['x_real_time_median']:.1f}x real time, median of {args.repeats}; the "
          f"plant takes {100 * cl['plant_share_of_wall']:.0f} % of it, {cl['plant_ida_steps_per_cycle']:.1f} IDA steps "
          f"a cycle")
    for key in ("wall_clock_250Hz", "wall_clock_500Hz"):
        w = report[key]
        j = w["jitter_us"]
        print(f"  {key.replace('_', ' ')}: {w['cycles']} cycles in {w['seconds']:.1f} s, {w['late_cycles']} late "
              f"({w['late_percent']:.3f} %), {w['skipped_slots']} slots skipped; SYNC jitter p50 {j['p50']:.0f} us, "
              f"p99 {j['p99']:.0f} us, max {j['max']:.0f} us")


if __name__ == "__main__":
    main()
