"""The SYNC of a real-time run comes from python-can's periodic sending, not from the
controller's loop: its period on the bus is the configured one; an RPDO that misses its
SYNC is counted as a missed window, and the drive reuses its last target -- counted by
the controller from the send and SYNC times, and independently by the simulated drive
from the frames it received. SCHED_FIFO and CPU affinity are taken on request, refused
clearly when not permitted, and put back after the run."""

import os
import time

import numpy as np
import pytest

from usrt.control import ActuationModule, Phase
from usrt.control.scheduling import check_realtime
from usrt.errors import InputError

from helpers import RT_PRIORITY
from hil_rig import assert_left_de_energised, smooth_move

pytestmark = pytest.mark.wall_clock


def sync_times(ear):
    """Timestamps of the SYNCs the listener heard (the virtual bus stamps a frame as it is sent)."""
    times = []
    while (m := ear.bus.recv(0)) is not None:
        if m.arbitration_id == 0x80:
            times.append(m.timestamp)
    return np.array(times)


def test_lockstep_sends_one_sync_a_cycle_on_the_controllers_clock(make_run):
    run = make_run()
    report = run.run()
    c = run.controller
    assert report.fault is None and len(sync_times(run.ear)) == c.cycle == c.syncs
    assert np.diff(np.frombuffer(c.sync_times)) == pytest.approx(np.full(c.syncs - 1, c.period), abs=1e-12)
    assert c.window_misses == type(c.window_misses)("B") and {d.missed_windows for d in c.drives} == {0}


def test_the_sync_period_on_the_bus_is_the_configured_one(make_run):
    """Heard by a listener on the bus: the SYNCs' period (their median interval) is the
    configured 4 ms, and there are no more of them than the run's length allows
    (python-can's thread keeps an absolute schedule; the SYNCs it would make up after a
    stall in a burst are left out)."""
    run = make_run(setpoints=smooth_move(ActuationModule().validate(), seconds=0.3), rt_priority=RT_PRIORITY)
    started = time.time()
    report = run.run(realtime=True)
    ended = time.time()
    c = run.controller
    heard = sync_times(run.ear)
    # the controller saw every SYNC but one that may have come after its last cycle read the bus
    assert report.fault is None and len(heard) - 1 <= c.syncs <= len(heard)
    # the median interval: a stall of the SYNC thread on the busy test machine is one long interval
    assert np.median(np.diff(heard)) == pytest.approx(c.period, rel=0.01)
    assert len(heard) <= (ended - started) / c.period + 1


def test_a_slow_cycle_misses_a_window_and_the_drive_reuses_its_target(make_run):
    """The module's poll stalls for 1.5 periods in one cycle mid-stream: that cycle's RPDOs
    go out after the SYNC they were for. The controller counts the missed window for
    every drive; each simulated drive, from the frames it got, applied its previous RPDO
    again at that SYNC. The two counts agree SYNC by SYNC (any other late cycle of the
    busy test machine included)."""
    run = make_run(rt_priority=RT_PRIORITY)
    sim = run.sim
    stalled = []
    poll = sim.poll

    def on_cycle(c):
        if c.phase is Phase.STREAM and c.cycle - c.phase_start == 40 and not stalled:
            stalled.append(c.syncs)  # the next cycle's RPDOs are for SYNC c.syncs + 1

    def stalling_poll(timeout=0.0):
        if len(stalled) == 1:
            stalled.append(True)
            time.sleep(1.5 * run.controller.period)
        poll(timeout)

    sim.poll = stalling_poll
    report = run.run(realtime=True, on_cycle=on_cycle)
    c = run.controller
    assert report.fault is None and c.phase is Phase.DONE
    missed = stalled[0] + 1
    for d in c.drives:
        reused = sim.drives[d.motor.node_id].reused_at
        assert missed in d.missed_at and d.missed_at == reused, (d.motor.name, d.missed_at, reused)
    assert c.window_misses[missed] == 6
    summary = report.timing.summary(c)
    assert summary["missed_windows"] == {d.motor.name: len(d.missed_at) for d in c.drives}
    assert_left_de_energised(run)


def test_sched_fifo_is_taken_for_the_run_and_put_back(make_run):
    if not hasattr(os, "sched_setscheduler"):
        pytest.skip("this platform has no SCHED_FIFO")
    try:
        check_realtime(1)
    except InputError as e:
        pytest.skip(f"this process may not use SCHED_FIFO: {e}")
    before = os.sched_getscheduler(0), os.sched_getparam(0).sched_priority, os.sched_getaffinity(0)
    seen = []
    cpu = max(before[2])
    run = make_run(setpoints=smooth_move(ActuationModule().validate(), seconds=0.1), rt_priority=1, rt_cpus=[cpu])
    report = run.run(realtime=True, on_cycle=lambda c: seen.append((os.sched_getscheduler(0),
                                                                   os.sched_getparam(0).sched_priority,
                                                                   frozenset(os.sched_getaffinity(0)))))
    assert report.fault is None and set(seen) == {(os.SCHED_FIFO, 1, frozenset({cpu}))}
    assert (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority, os.sched_getaffinity(0)) == before
    summary = report.timing.summary(run.controller)
    assert summary["rt_priority"] == 1 and summary["cpus"] == [cpu]


def test_sched_fifo_refused_is_said_before_anything_is_sent(make_run, monkeypatch):
    def refuse(*args):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    with pytest.raises(InputError, match=r"--rt-priority 50: this process may not use SCHED_FIFO \(it needs "
                                         r"CAP_SYS_NICE, or an RLIMIT_RTPRIO of at least 50: ulimit -r 50\)"):
        make_run(rt_priority=50)
    with pytest.raises(InputError, match=r"--rt-priority 0: SCHED_FIFO priorities are 1\.\.99"):
        check_realtime(0)
    with pytest.raises(InputError, match="--rt-cpus 4096: CPU 4096 is not one this process may run on"):
        check_realtime(cpus=[4096])
