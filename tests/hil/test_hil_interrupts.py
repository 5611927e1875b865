"""Stops from outside the bus: a stop request, SIGINT (once and twice), SIGTERM and an
exception in the cycle loop quick-stop every drive in the cycle that sees them, in every
phase, and every drive ends disabled; a bring-up interrupted or failed leaves no drive
energised; the log streams to disk as the run goes."""

import copy
import os
import signal

import pytest

from usrt.control import Controller, Phase
from usrt.control.cia402 import STATE_CODE
from usrt.control.cia402 import CW_DISABLE_VOLTAGE, CW_QUICK_STOP
from usrt.control.cycle_log import partial_path
from usrt.control.interrupts import StopOnSignals
from usrt.errors import BringUpError, Interrupted

from helpers import csv_rows
from hil_rig import assert_left_de_energised, enabled_by_an_earlier_master, log_is_complete, patient_module

DISABLED = {"SWITCH ON DISABLED"}
QUICK_STOP_ACTIVE = STATE_CODE["QUICK STOP ACTIVE"]


@pytest.fixture
def make_run(make_run):
    """conftest's, on a patient module unless given one (these tests interrupt the bring-up
    and the cycles; a loaded host holding the drives' thread is not what they test)."""
    return lambda module=None, **kw: make_run(module=module or patient_module(), **kw)


def when(phase, then, cycles_into=0):
    """on_cycle: ``then(controller)`` once, ``cycles_into`` cycles after ``phase`` began."""
    done = []

    def on_cycle(c):
        if not done and c.phase is phase and c.cycle - c.phase_start >= cycles_into + 1:
            done.append(c.cycle)
            then(c)
    on_cycle.at = done
    return on_cycle


def check_quick_stopped_from(c, cycle):
    """Every cycle from ``cycle`` on sent the quick stop to every drive until each was at
    rest, then Disable Voltage to the end; none before."""
    words = [cw for cw in c.log.column("controlword")]
    phases = [row[2] for row in c.log.cycles]
    disabled = phases.index("disable", cycle)
    assert set(phases[cycle:disabled]) == {"stopping"} and set(phases[disabled:-1]) == {"disable"}
    assert all(w == (CW_QUICK_STOP,) * 6 for w in words[cycle:disabled])
    assert all(w == (CW_DISABLE_VOLTAGE,) * 6 for w in words[disabled:])
    assert words[cycle - 1] != (CW_QUICK_STOP,) * 6
    assert c.phase is Phase.STOPPED and phases[-1] == "stopped"


@pytest.mark.parametrize("phase, cycles_into", [(Phase.ENABLE, 1), (Phase.APPROACH, 20), (Phase.STREAM, 40),
                                                (Phase.SETTLE, 0), (Phase.DISABLE, 0)])
def test_a_stop_request_quick_stops_in_the_next_cycle_in_every_phase(make_run, phase, cycles_into):
    module = patient_module()
    for m in module.motors:
        m.zero_counts = 3000  # the drives start at 0: an approach of 3000 counts, 40 cycles
    run = make_run(module=module)
    hook = when(phase, lambda c: c.request_stop("a test"), cycles_into)
    report = run.run(on_cycle=hook)
    c = run.controller
    after = hook.at[0]  # the request came between this cycle and the one before
    assert isinstance(report.fault, Interrupted) and report.fault.cycle == after
    assert report.fault.phase == phase.value and report.fault.signal is None
    check_quick_stopped_from(c, after)
    assert log_is_complete(c)
    if phase in (Phase.APPROACH, Phase.STREAM, Phase.SETTLE):
        # the quick stop was confirmed in a TPDO, then rest (bit 10), before Disable Voltage
        states = [row[8] for row in c.log.cycles[after:]]
        assert any(s == (QUICK_STOP_ACTIVE,) * 6 for s in states)
    assert_left_de_energised(run)
    # each drive confirmed it in a TPDO: the controller saw it too
    assert {d.state_name for d in c.drives} == DISABLED and c.not_disabled == {}


def test_sigint_while_streaming_stops_then_raises_after_the_log(make_run, tmp_path):
    """A real SIGINT, and a second one while the drives are stopping: both only ask for the
    stop; the stop runs to the end, the log is written, then the KeyboardInterrupt comes."""
    run = make_run()
    sent = []

    def on_cycle(c):
        if c.phase is Phase.STREAM and not sent:
            sent.append(c.cycle)
            os.kill(os.getpid(), signal.SIGINT)
        elif c.phase is Phase.STOPPING and len(sent) == 1:
            sent.append(c.cycle)
            os.kill(os.getpid(), signal.SIGINT)

    path = tmp_path / "can_log.csv"
    with pytest.raises(KeyboardInterrupt):
        run.run(log_path=path, on_cycle=on_cycle)
    c = run.controller
    assert len(sent) == 2 and isinstance(c.fault, Interrupted) and c.fault.signal == signal.SIGINT
    assert c.fault.reason == "SIGINT" and c.fault.cycle == sent[0]
    check_quick_stopped_from(c, sent[0])
    assert_left_de_energised(run)
    rows = csv_rows(path)
    assert len(rows) == 6 * c.cycle and {r["controlword"] for r in rows[-6:]} == {"0x0000"}
    assert not os.path.exists(partial_path(path))
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # put back


def test_an_outer_holder_keeps_the_signal(make_run):
    run = make_run()
    hook = when(Phase.STREAM, lambda c: os.kill(os.getpid(), signal.SIGTERM), 10)
    with StopOnSignals(run.controller, redeliver=False) as held:
        report = run.run(on_cycle=hook)
    assert held.received == [signal.SIGTERM]
    assert isinstance(report.fault, Interrupted) and report.fault.reason == "SIGTERM"
    check_quick_stopped_from(run.controller, hook.at[0])
    assert_left_de_energised(run)


def test_an_exception_in_the_cycle_loop_quick_stops_before_it_is_raised(make_run, tmp_path):
    run = make_run()

    def broken(c):
        raise RuntimeError("a bug in the caller's callback")

    path = tmp_path / "can_log.csv"
    hook = when(Phase.STREAM, broken, 20)
    with pytest.raises(RuntimeError, match="a bug in the caller's callback"):
        run.run(log_path=path, on_cycle=hook)
    c = run.controller
    assert isinstance(c.fault, Interrupted) and "RuntimeError in the cycle loop" in c.fault.reason
    check_quick_stopped_from(c, hook.at[0])
    assert_left_de_energised(run)
    assert len(csv_rows(path)) == 6 * c.cycle


def test_cycles_that_keep_failing_still_stop_and_disable(make_run):
    """The module itself raises every cycle from some point on (say the plant fails): the
    cycle after the first failure sends the quick stop, the second failure sends it bare,
    then Disable Voltage after the quick stop's time, and the exception is raised; the
    drives act on it when they next read the bus, and the run's end secures them by SDO."""
    run = make_run()
    run.bring_up()
    c, sim = run.controller, run.sim

    class Failing:
        broken = False

        def poll(self):
            self.broken |= c.phase is Phase.STREAM and c.cycle - c.phase_start > 30
            if self.broken:
                raise OSError("the module's link is gone")
            sim.poll()

        def advance(self, dt):
            sim.advance(dt)

    from usrt.control import run_lockstep

    with pytest.raises(OSError, match="link is gone"):
        run_lockstep(c, Failing())
    assert c.log.column("controlword")[-1] == (CW_QUICK_STOP,) * 6
    assert set(sim.states().values()) == {"OPERATION ENABLED"}  # nothing read yet
    sim.poll()
    assert set(sim.states().values()) == DISABLED
    run.finish()  # as StreamRun.run ends: no TPDO confirmed it, the SDO reads do
    assert c.not_disabled == {} and {d.state_name for d in c.drives} == DISABLED
    assert_left_de_energised(run)


def test_an_interrupted_bring_up_leaves_no_drive_energised(make_run):
    """A new master's bring-up is interrupted by SIGINT halfway through the SDO
    configuration; every drive (left enabled by an earlier master) ends quick-stopped,
    then disabled by SDO, and in NMT PRE-OPERATIONAL."""
    run = make_run()
    enabled_by_an_earlier_master(run)
    second = Controller(run.module, run.bus, run.setpoints)
    configure = second._configure

    def interrupted_at_the_third_drive(i, drive, first_of_node):
        if i == 2:
            os.kill(os.getpid(), signal.SIGINT)
        configure(i, drive, first_of_node)

    second._configure = interrupted_at_the_third_drive
    with StopOnSignals(second, redeliver=False) as held, run.sim.serving():
        with pytest.raises(Interrupted, match="interrupted by SIGINT during the bring-up: every drive stopped and "
                                              "disabled"):
            second.bring_up()
    assert held.received == [signal.SIGINT]
    assert_left_de_energised(run)


def test_a_failed_bring_up_leaves_no_drive_energised(make_run):
    run = make_run()
    enabled_by_an_earlier_master(run)
    module = copy.deepcopy(run.module)
    module.motors[3].counts_per_rev = 8192  # the fourth drive's encoder does not match
    second = Controller(module, run.bus, run.setpoints)
    with run.sim.serving(), pytest.raises(BringUpError, match=r"node 4 \(m4\): its encoder has 4096/1"):
        second.bring_up()
    assert_left_de_energised(run)


def test_a_stop_requested_before_the_bring_up_sends_nothing(make_run, channel_pair):
    master, ear = channel_pair
    run = make_run()
    c = Controller(run.module, master, run.setpoints)
    c.request_stop("a test")
    with pytest.raises(Interrupted, match="interrupted by a test during the bring-up: nothing was sent"):
        c.bring_up()
    assert ear.recv(0.05) is None


def test_the_log_streams_to_disk_as_the_run_goes(make_run, tmp_path):
    run = make_run(keep_log=False)
    path = tmp_path / "can_log.csv"
    seen = []

    def on_cycle(c):
        if c.cycle == 100:
            rows = csv_rows(partial_path(path))
            seen.append(len(rows))
            assert [int(r["cycle"]) for r in rows[::6]] == list(range(100))
            assert not path.exists()

    report = run.run(log_path=path, on_cycle=on_cycle)
    assert report.fault is None and seen == [600]
    assert_left_de_energised(run)  # the normal end
    assert run.controller.log.cycles == []  # nothing held in memory
    assert len(csv_rows(path)) == 6 * report.cycles and not os.path.exists(partial_path(path))


def test_a_signal_the_process_ignores_stays_ignored(make_run):
    """``nohup usrt-run --can ...``: SIGHUP is ignored (SIG_IGN) when the run starts. Old:
    StopOnSignals put its handler in, and the hang-up the user had asked to be ignored
    quick-stopped the run. Now SIGHUP stays ignored (the run streams to its end), while
    SIGTERM still stops it."""
    if not hasattr(signal, "SIGHUP"):
        pytest.skip("no SIGHUP on this platform")
    before = signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        run = make_run()
        hook = when(Phase.STREAM, lambda c: os.kill(os.getpid(), signal.SIGHUP), 10)
        with StopOnSignals(run.controller, redeliver=False) as held:
            assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
            assert signal.getsignal(signal.SIGTERM) == held._handle
            report = run.run(on_cycle=hook)
        assert hook.at and held.received == [] and report.fault is None
        assert run.controller.phase is Phase.DONE
        assert_left_de_energised(run)
        assert signal.getsignal(signal.SIGHUP) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGHUP, before)
