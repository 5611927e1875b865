"""Tracking: the reference sweep streamed to the six simulated drives; lockstep logs are
byte-identical run to run."""

import numpy as np
import pytest

from firmware_sim import ConstantLoad
from usrt.control import ActuationModule, Phase

from helpers import RT_PRIORITY
from hil_rig import assert_left_de_energised, log_is_complete, solved_sweep, smooth_move

# Stated bound on the sweep: 150 counts = 0.23 mm of cable at the default spool and gear
# (651 898 counts/m), at motor speeds up to ~290 rad/s and the default 40 Hz drive loop.
SWEEP_BOUND_COUNTS = 150


def stream_errors(controller):
    rows = [c for c in controller.log.cycles if c[2] == "stream"]
    return np.array([[e for e in c[5]] for c in rows], dtype=float)


def test_every_motor_follows_the_reference_sweep(make_run, tmp_path):
    module = ActuationModule().validate()
    sp = solved_sweep(module)
    run = make_run(setpoints=sp, module=module)
    report = run.run(log_path=tmp_path / "can_log.csv")
    c = run.controller
    assert report.fault is None and c.phase is Phase.DONE
    assert log_is_complete(c)
    errors = stream_errors(c)
    assert len(errors) == len(sp.t)
    assert np.isfinite(errors).all()
    peak = np.abs(errors).max(axis=0)
    assert (peak < SWEEP_BOUND_COUNTS).all(), peak
    # the motors really moved: the sweep spans tens of thousands of counts
    span = sp.position.max(axis=0) - sp.position.min(axis=0)
    assert span.max() > 50_000
    # every drive came to rest where the sweep ended, then was disabled: braked, no torque
    phases = [row[2] for row in c.log.cycles]
    settled = phases.index("disable")
    assert phases[settled - 1] == "settle" and phases[-1] == "done"
    assert np.abs(np.array(c.log.cycles[settled][4]) - sp.position[-1]).max() < 20
    assert_left_de_energised(run)


def test_feed_forward_cancels_the_cable_load(make_run):
    """A constant 20 N cable load. With the tension feed-forward the drives follow as if
    unloaded; without it each settles short by the closed-form sag tau / Kp."""
    module = ActuationModule().validate()
    tension = 20.0
    m = module.motors[0]
    torque = tension * m.spool_radius / m.gear_ratio  # the cable's torque on each shaft

    def errors(feed_forward_tension, load_torque):
        run = make_run(setpoints=smooth_move(module, tension=feed_forward_tension), module=module,
                       loads={n: ConstantLoad(load_torque) for n in range(1, 7)})
        run.run()
        return stream_errors(run.controller), run.sim.drives[1]

    with_ff, drive = errors(tension, torque)
    without_ff, _ = errors(0.0, torque)
    unloaded, _ = errors(0.0, 0.0)
    sag_counts = torque / drive.kp / drive.rad_per_count
    assert sag_counts > 8  # the effect is well above the encoder's resolution
    settled = slice(25, None)  # 0.1 s into the stream: the feed-forward ramped in over the approach
    assert np.abs(with_ff[settled] - unloaded[settled]).max() <= 1.0
    # the load pulls cable out: the actual position overshoots the target
    assert (without_ff[settled] - unloaded[settled]).mean() == pytest.approx(-sag_counts, abs=1.0)


def test_lockstep_logs_are_byte_identical(make_run, tmp_path):
    module = ActuationModule().validate()
    sp = solved_sweep(module)
    paths = []
    for k in range(2):
        run = make_run(setpoints=sp, module=module)
        path = tmp_path / f"log{k}.csv"
        run.run(log_path=path)
        paths.append(path)
    a, b = (p.read_bytes() for p in paths)
    assert len(a) > 100_000 and a == b


def test_realtime_runner_keeps_the_cycle(make_run):
    """The wall-clock runner on the same step(): every cycle runs and is logged, one a
    SYNC but for the slots it skipped; its timing is reported (the figures are the
    benchmark's, not asserted here)."""
    module = ActuationModule().validate()
    run = make_run(setpoints=smooth_move(module, seconds=0.2), module=module, rt_priority=RT_PRIORITY)
    report = run.run(realtime=True)
    c = run.controller
    assert report.fault is None and c.phase is Phase.DONE
    assert log_is_complete(c)
    timing = report.timing
    assert timing.count == report.cycles and timing.source.startswith("python-can thread")
    # one cycle a SYNC slot but for the slots skipped, the first before the first SYNC, the last
    # an offset after the SYNC before it
    assert report.wall_s >= (report.cycles + timing.skipped_slots - 2) * c.period + timing.offset
    assert_left_de_energised(run)


def test_a_module_served_on_the_wall_clock(channel_pair):
    """firmware_sim standalone (serve_forever, its own thread and clock), as
    usrt-firmware-sim runs it, against the real-time runner. Timing here shares two cores
    with the test run, so the staleness limits are relaxed; the protocol is the same."""
    import threading

    from firmware_sim import SimulatedModule
    from usrt.control import Controller, run_realtime

    master, device = channel_pair
    module = ActuationModule().validate()
    module.can.tpdo_timeout_cycles, module.can.enable_timeout_s = 50, 2.0
    sim = SimulatedModule(device)
    stop = threading.Event()
    thread = threading.Thread(target=sim.serve_forever, args=(stop,), daemon=True)
    thread.start()
    try:
        c = Controller(module, master, smooth_move(module, seconds=0.3), keep_log=True)
        c.bring_up()
        report = run_realtime(c, priority=RT_PRIORITY)
        c.finish()
    finally:
        stop.set()
        thread.join()
        sim.shutdown()
    assert report.fault is None and c.phase is Phase.DONE and c.not_disabled == {}
    assert set(sim.states().values()) == {"SWITCH ON DISABLED"}
    assert np.abs(stream_errors(c)).max() < 400  # the jitter of two threads on a shared machine
