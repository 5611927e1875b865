"""Tracking: the reference sweep streamed to the six simulated drives; lockstep logs are
byte-identical run to run."""

import os

import can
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


@pytest.mark.wall_clock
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


def longest_run(flags):
    """The most consecutive true entries."""
    run = best = 0
    for f in flags:
        run = run + 1 if f else 0
        best = max(best, run)
    return best


@pytest.mark.wall_clock
def test_a_module_served_on_the_wall_clock(channel_pair):
    """firmware_sim standalone (serve_forever, its own thread and clock), as
    usrt-firmware-sim runs it, against the real-time runner. Timing here shares two cores
    with the test run, so the staleness limits are relaxed; the protocol is the same.

    The drives run on the wall clock, in a thread that shares the GIL with the master's:
    a frame that came while that thread was held up is taken at the module time it had
    reached, at most the longest hold-up earlier than it came (a SYNC starts its segment
    that early, the TPDO answering it reports the position of then); a SYNC period longer
    or shorter than nominal ends a segment that much early or late; a target that missed
    its window is reused. The following error may exceed that of the same drives and move
    run in lockstep (no delays at all) by the distance the target moves in those times,
    each measured in this run, and by nothing else."""
    import threading
    import time

    from firmware_sim import SimulatedModule
    from usrt.control import Controller, run_lockstep, run_realtime

    master, device = channel_pair
    module = ActuationModule().validate()
    module.can.enable_timeout_s = 2.0
    # the bound below is the check: the stale-TPDO, SYNC-loss and following-error limits out of
    # its way (a shared machine holding the drives' thread 0.2 s trips them)
    module.can.tpdo_timeout_cycles, module.can.sync_loss_ms = 250, 1000
    for m in module.motors:
        m.following_error_limit = 100_000
    sp = smooth_move(module, seconds=0.3)

    # the reference: the same drives (no loads) and the same move, in lockstep, on a channel of its own
    buses = [can.Bus(interface="virtual", channel=f"usrt-test-{os.getpid()}-lockstep") for _ in range(2)]
    sim = SimulatedModule(buses[1])
    try:
        c = Controller(module, buses[0], sp, keep_log=True)
        with sim.serving():
            c.bring_up()
        assert run_lockstep(c, sim).fault is None and c.phase is Phase.DONE
        c.finish()
    finally:
        sim.shutdown()
        for bus in buses:
            bus.shutdown()
    lockstep = np.abs(stream_errors(c)).max(axis=0)

    sim = SimulatedModule(device)
    steps = []  # (when, s since the last): how long a frame waited at most, when it came then
    advance = sim.advance
    sim.advance = lambda dt: (steps.append((time.monotonic(), dt)), advance(dt))
    streaming = []  # when each streaming cycle ran
    stop = threading.Event()
    thread = threading.Thread(target=sim.serve_forever, args=(stop,), daemon=True)
    thread.start()
    try:
        c = Controller(module, master, sp, keep_log=True)
        c.bring_up()
        report = run_realtime(c, priority=RT_PRIORITY, on_cycle=lambda c: c.phase is Phase.STREAM and
                              streaming.append(time.monotonic()))
        c.finish()
    finally:
        stop.set()
        thread.join()
        sim.shutdown()
    assert report.fault is None and c.phase is Phase.DONE and c.not_disabled == {}
    assert set(sim.states().values()) == {"SWITCH ON DISABLED"}

    errors = np.abs(stream_errors(c))
    assert len(errors) == len(sp.t)
    speed = np.abs(np.diff(sp.position, axis=0)).max(axis=0) / c.period  # counts/s, per motor
    # the stream's frames: from two cycles before its first to two after its last (the TPDOs answering it)
    begin, end = streaming[0] - 2 * c.period, streaming[-1] + 2 * c.period
    held_up = max(dt for when, dt in steps if begin <= when and when - dt <= end)
    sync_jitter = np.abs(report.timing.sync_intervals_s(c) - c.period).max()
    reused = longest_run(np.frombuffer(c.window_misses, dtype=np.uint8) > 0) * c.period
    bound = lockstep + speed * (held_up + sync_jitter + reused)
    assert (errors.max(axis=0) <= bound).all(), (errors.max(axis=0), lockstep, held_up, sync_jitter, reused)
    # the move is tracked, not only bounded: its span is many times the lockstep error
    assert (np.ptp(sp.position, axis=0) > 20 * lockstep).all()
