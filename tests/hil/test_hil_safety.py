"""The ways out an audit of the paths that drive motors found open: a terminal hangup
(SIGHUP) or Ctrl-\\ (SIGQUIT) mid-run; frames no drive sends -- SocketCAN's error frames,
whose identifiers are error classes (0x081: a bus error and a transmit timeout, the EMCY
COB-ID of node 1; 0x181: a restart and a bus error, node 1's TPDO), remote requests and
extended identifiers -- read as PDOs and EMCYs; a bus-off that went unnoticed; a drive
left enabled by an earlier master, configured with its power stage on; and a lockstep run
with nothing to pace it."""

import os
import signal
import time

import can
import pytest

from usrt.control import Controller, Phase
from usrt.control.cia402 import CW_DISABLE_VOLTAGE, CW_QUICK_STOP, POWERED
from usrt.control.streaming import StreamRun
from usrt.errors import DriveFault, InputError, Interrupted

from helpers import RT_PRIORITY
from hil_rig import (assert_left_de_energised, at_stream_cycle, enabled_by_an_earlier_master, patient_module,
                     smooth_move)


@pytest.fixture
def make_run(make_run):
    """conftest's, on a patient module (these tests stop the cycles, not the bring-up)."""
    return lambda module=None, **kw: make_run(module=module or patient_module(), **kw)


@pytest.fixture
def held_outside():
    """held_outside(signum): a handler of the test's own for ``signum`` while the test runs
    (the process's default would end it); the signals it got, in order."""
    got, previous = [], {}

    def hold(signum):
        previous[signum] = signal.signal(signum, lambda s, frame: got.append(s))
        return got

    yield hold
    for signum, handler in previous.items():
        signal.signal(signum, handler)


def quick_stopped_from(c, cycle):
    """Every cycle from ``cycle`` on sent the quick stop to every drive, then Disable
    Voltage; the one before did not."""
    words = c.log.column("controlword")
    phases = [row[2] for row in c.log.cycles]
    disabled = phases.index("disable", cycle)
    n = len(c.drives)
    return set(phases[cycle:disabled]) == {"stopping"} and \
        all(w == (CW_QUICK_STOP,) * n for w in words[cycle:disabled]) and \
        all(w == (CW_DISABLE_VOLTAGE,) * n for w in words[disabled:]) and words[cycle - 1] != (CW_QUICK_STOP,) * n


@pytest.mark.parametrize("signum", [signal.SIGHUP, signal.SIGQUIT])
def test_a_hangup_or_a_quit_quick_stops_every_drive_then_takes_its_effect(make_run, held_outside, signum):
    """The terminal that ran the command closes (SIGHUP) or Ctrl-\\ (SIGQUIT) mid-stream:
    the signal is a stop request, as SIGINT is -- the quick stop in the next cycle, every
    drive disabled -- and reaches the handler outside once the run is over, once."""
    got = held_outside(signum)
    run = make_run()
    hook = at_stream_cycle(20, lambda c: os.kill(os.getpid(), signum))
    report = run.run(on_cycle=hook)
    c = run.controller
    assert isinstance(report.fault, Interrupted), report.fault
    assert report.fault.signal == signum and report.fault.reason == signal.Signals(signum).name
    assert report.fault.cycle == hook.at[0] and quick_stopped_from(c, hook.at[0])
    assert c.phase is Phase.STOPPED
    assert_left_de_energised(run)
    assert got == [signum]


def test_usrt_run_stopped_by_a_hangup_exits_with_129(tmp_path, monkeypatch, held_outside, capsys):
    """``usrt-run --can``: SIGHUP while streaming ends the command as SIGINT does (the
    drives quick-stopped and disabled, can_log.csv and summary.json written), with 128 + 1."""
    import json

    from usrt.cli import main

    held_outside(signal.SIGHUP)
    step, sent = Controller.step, []

    def step_then_hang_up(c):
        if c.phase is Phase.STREAM and c.cycle - c.phase_start == 30 and not sent:
            sent.append(c.cycle)
            os.kill(os.getpid(), signal.SIGHUP)
        return step(c)

    monkeypatch.setattr(Controller, "step", step_then_hang_up)
    out = tmp_path / "o"
    assert main(["--trajectory", os.path.join(os.path.dirname(__file__), "..", "..", "examples", "sweep.csv"),
                 "--can", "--sim", "--out", str(out), "--quiet"]) == 128 + signal.SIGHUP
    assert "usrt-run: CAN: interrupted by SIGHUP" in capsys.readouterr().err
    can_section = json.loads((out / "summary.json").read_text())["can"]
    assert can_section["fault"]["signal"] == "SIGHUP" and can_section["fault"]["cycle"] == sent[0]  # before that step
    assert set(can_section["drive_states"].values()) == {"SWITCH ON DISABLED"}


def frames_no_drive_sends(channel):
    """What a SocketCAN bus in trouble hands the master among the drives' frames."""
    emcy_like = can.Message(arbitration_id=0x081, is_error_frame=True, is_extended_id=False,
                            data=bytes([0x10, 0x23, 0x03, 0, 0, 0, 0x60, 0]))  # as an EMCY 0x2310 from node 1
    tpdo_like = can.Message(arbitration_id=0x181, is_error_frame=True, is_extended_id=False,
                            data=bytes([0x40, 0x00, 0xFF, 0xFF, 0xFF, 0x7F, 0, 0]))  # as node 1 SWITCH ON DISABLED
    remote = can.Message(arbitration_id=0x182, is_remote_frame=True, is_extended_id=False, dlc=8)
    extended = can.Message(arbitration_id=0x183, is_extended_id=True, data=bytes([0x40, 0, 0, 0, 0, 0, 0, 0]))
    bus = can.Bus(interface="virtual", channel=channel)
    try:
        for msg in (emcy_like, tpdo_like, remote, extended):
            bus.send(msg)
    finally:
        bus.shutdown()


def test_error_remote_and_extended_frames_are_never_read_as_a_drives(make_run):
    """Old: the error frame 0x081 read as an EMCY from drive 1, 0x181 as its TPDO (a
    drive that left OPERATION ENABLED, 2^31 counts away), a remote request for TPDO 2 as
    a TPDO with no data, stopping the run. Now they are passed over (the error frames
    counted) and the run ends normally."""
    run = make_run()
    channel = run.config["channel"]
    report = run.run(on_cycle=at_stream_cycle(20, lambda c: frames_no_drive_sends(channel)))
    c = run.controller
    assert report.fault is None and c.phase is Phase.DONE
    assert c.error_frames == 2 and c.emcy_log == []
    assert_left_de_energised(run)


@pytest.mark.wall_clock
def test_in_real_time_error_frames_are_never_read_as_a_drives(make_run):
    """The same frames in a real-time run (the cycle's other reading loop)."""
    run = make_run(setpoints=smooth_move(patient_module(), seconds=0.3), rt_priority=RT_PRIORITY)
    channel = run.config["channel"]
    report = run.run(realtime=True, on_cycle=at_stream_cycle(10, lambda c: frames_no_drive_sends(channel)))
    c = run.controller
    assert report.fault is None and c.phase is Phase.DONE, report.fault
    assert c.error_frames == 2 and c.emcy_log == []
    assert_left_de_energised(run)


def test_a_bus_off_stops_the_run(make_run):
    """An error frame of class bus-off (0x040): the master's controller has left the bus,
    the drives hear nothing from it; the run is quick-stopped (sent when it is back) and
    the drives disabled."""
    run = make_run()
    channel = run.config["channel"]

    def bus_off(c):
        bus = can.Bus(interface="virtual", channel=channel)
        bus.send(can.Message(arbitration_id=0x040, is_error_frame=True, is_extended_id=False, data=bytes(8)))
        bus.shutdown()

    hook = at_stream_cycle(20, bus_off)
    report = run.run(on_cycle=hook)
    c = run.controller
    assert isinstance(report.fault, DriveFault) and "bus-off" in report.fault.reason and report.fault.node is None
    assert report.fault.cycle == hook.at[0] and quick_stopped_from(c, hook.at[0])
    assert c.error_frames == 1
    assert_left_de_energised(run)


def test_a_drive_left_enabled_is_disabled_before_it_is_configured(make_run):
    """An earlier master died with the drives in OPERATION ENABLED (drives without a SYNC
    loss timeout stay so: here no module time passes until the next master comes). The new
    bring-up stops and disables each by SDO before it
    writes anything to it -- the mode of operation above all, which a drive takes at once
    -- and the run then enables them from SWITCH ON DISABLED and ends normally."""
    run = make_run()
    enabled_by_an_earlier_master(run)

    writes = []  # (node, index, the drive's state) of each SDO write to a drive's own objects
    for node, d in run.sim.drives.items():
        d.node.add_write_callback(lambda index, subindex, od, data, d=d: writes.append((d.id, index, d.sm.state)))
    second = Controller(run.module, run.bus, run.setpoints, keep_log=True)
    with run.sim.serving():
        second.bring_up()
    configured = [(node, index, state) for node, index, state in writes if index >= 0x6000 and index != 0x6040]
    assert {index for _, index, _ in configured} >= {0x6060, 0x6072, 0x605A}
    assert [w for w in configured if w[2] in POWERED] == []
    assert second.found_powered == {m.name: "OPERATION ENABLED" for m in run.module.motors}
    assert set(run.sim.states().values()) == {"SWITCH ON DISABLED"}

    from usrt.control import run_lockstep

    report = run_lockstep(second, run.sim)
    assert report.fault is None and second.phase is Phase.DONE
    assert [row[2] for row in second.log.cycles[:3]] == ["enable"] * 3  # enabled from SWITCH ON DISABLED
    run.controller = second
    run.finish()  # as StreamRun.run ends
    assert_left_de_energised(run)


def test_lockstep_without_the_simulated_module_is_refused():
    """Lockstep has no clock but the simulated module's: on drives of their own its SYNCs
    would come as fast as the loop runs. Refused before any frame."""
    channel = f"usrt-test-{os.getpid()}-lockstep-refused"
    ear = can.Bus(interface="virtual", channel=channel)
    module = patient_module()
    run = StreamRun(module, smooth_move(module), {"interface": "virtual", "channel": channel})
    try:
        with pytest.raises(InputError, match="realtime=False: a lockstep run is paced by the simulated module") as e:
            run.run(realtime=False)
        assert str(e.value).endswith("; nothing was sent")
        # after a bring-up of the caller's (its flag here: no drive answers on this channel), frames
        # were sent; the refusal says which were not (old: "nothing was sent" all the same)
        run.brought_up = True
        with pytest.raises(InputError) as e:
            run.run(realtime=False)
        assert str(e.value).endswith("; nothing was sent since the bring-up: the drives are as bring_up() left them")
    finally:
        run.close()
    try:
        assert ear.recv(0.05) is None
    finally:
        ear.shutdown()


def test_a_stream_of_drives_of_their_own_is_real_time_by_default(tmp_path):
    """Solution.stream(config).run(folder) without the simulated module: real time (old:
    lockstep, unpaced). No drive answers here: the bring-up fails, after the mode is set."""
    import usrt

    sol = usrt.run(os.path.join(os.path.dirname(__file__), "..", "..", "examples", "sweep.csv"), model="kinematic")
    sol.module.can.boot_timeout_s = 0.05
    stream = sol.stream({"interface": "virtual", "channel": f"usrt-test-{os.getpid()}-no-drives"})
    try:
        section, failure = stream.run(str(tmp_path))
    finally:
        stream.close()
    assert section["mode"] == "real time" and "no boot-up from nodes 1, 2, 3, 4, 5, 6" in str(failure)


def test_a_trace_on_a_full_disk_never_fails_a_frame(make_run, tmp_path, monkeypatch):
    """The disk holding the trace fills mid-stream. Old: the trace's write raised out of
    the bus's send, through the quick stop's and the NMT command's, and the SDO securing
    never ran: every drive left OPERATION ENABLED. Now the frames go on untraced, the run
    ends normally, every drive disabled; then the trace's failure is raised, its partial
    file removed."""
    import errno

    from usrt.control import can_trace
    from usrt.control.cycle_log import partial_path

    full, logger = [], can.Logger

    class FillingDisk(can.Listener):
        def __init__(self, path):
            self.writer = logger(path)

        def on_message_received(self, msg):
            if full:
                raise OSError(errno.ENOSPC, "No space left on device")
            self.writer.on_message_received(msg)

        def stop(self):
            self.writer.stop()

    monkeypatch.setattr(can_trace.can, "Logger", FillingDisk)
    run = make_run(tracing=True)
    path = tmp_path / "run.log"
    with pytest.raises(OSError, match="No space left on device") as raised:
        run.run(trace_path=path, on_cycle=at_stream_cycle(20, lambda c: full.append(c.cycle)))
    assert_left_de_energised(run)
    c = run.controller
    assert c.fault is None and c.phase is Phase.DONE
    assert str(raised.value).startswith(f"the CAN trace {path} could not be written ([Errno 28] No space left")
    assert not os.path.lexists(partial_path(path)) and not path.exists()


def test_usrt_run_names_the_drives_a_hung_or_dead_master_would_leave_enabled(tmp_path, monkeypatch, capsys):
    """Drives without the heartbeat consumer (0x1016: the write aborts, no such object)
    have nothing configured that stops them should the master hang or die -- but for the
    SYNC loss timeout (0x2100), which a dead master's stopped SYNC sets off and a hung
    one's, sent on by the kernel, does not: usrt-run says so, naming them, on a run that
    otherwise succeeded."""
    from usrt.cli import main
    from usrt.control.cia402 import SYNC_LOSS_TIMEOUT
    from usrt.control.heartbeat import HEARTBEAT_CONSUMER

    optional, setting = Controller._optional_sdo, Controller._optional_setting
    monkeypatch.setattr(Controller, "_optional_sdo", lambda self, node, index, value, m:
                        False if index == SYNC_LOSS_TIMEOUT and m.node_id == 5 else
                        optional(self, node, index, value, m))
    monkeypatch.setattr(Controller, "_optional_setting", lambda self, d, what, index, sub, value:
                        False if index == HEARTBEAT_CONSUMER[0] and d.motor.node_id in (2, 5) else
                        setting(self, d, what, index, sub, value))
    assert main(["--trajectory", os.path.join(os.path.dirname(__file__), "..", "..", "examples", "sweep.csv"),
                 "--can", "--sim", "--out", str(tmp_path / "o"), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "usrt-run: warning: drive 5 took no heartbeat consumer and abort connection option (0x1016, 0x6007): " \
           "should this process hang or die (SIGKILL, power loss), it stays enabled, holding the last target, until " \
           "powered down" in err
    assert "usrt-run: warning: drive 2 took no heartbeat consumer and abort connection option (0x1016, 0x6007): " \
           "should this process hang (on SocketCAN the kernel goes on sending its SYNC: the SYNC loss timeout 0x2100 " \
           "acts only when it dies), it stays enabled" in err
    assert err.count("warning: drive") == 2


class OutageBus:
    """The master's bus failing every send for ``seconds`` from now (wall clock), as
    SocketCAN does while the controller is bus-off or its transmit queue full."""

    def __init__(self, bus, seconds):
        self._bus, self.until, self.failed = bus, time.monotonic() + seconds, 0

    def send(self, msg, timeout=None):
        if time.monotonic() < self.until:
            self.failed += 1
            raise can.CanOperationError("Transmit buffer full")
        self._bus.send(msg, timeout)

    def __getattr__(self, name):
        return getattr(self._bus, name)


def test_the_securing_by_sdo_outlasts_a_short_outage_of_the_bus(make_run):
    """The cycles were cut short mid-stream (every drive OPERATION ENABLED, none confirmed
    disabled) and, as the end of the run secures the drives by SDO, the master's sends fail
    for 0.45 s. Old: a transfer whose request could not be sent was given up at once, so
    the quick stops and Disable Voltage all went nowhere within the stop's 0.4 s wait:
    every drive left enabled. Now a request not sent is tried again as one not answered."""
    run = make_run()
    run.bring_up()
    c = run.controller
    while not (c.phase is Phase.STREAM and c.cycle - c.phase_start >= 20):
        c.step()
        run.sim.poll()
        run.sim.advance(c.period)
    assert set(run.sim.states().values()) == {"OPERATION ENABLED"}
    c.network.bus = outage = OutageBus(c.network.bus, 0.45)
    run.finish()
    assert outage.failed > 0
    assert {node: d.sm.state for node, d in run.sim.drives.items()} == \
        {node: "SWITCH ON DISABLED" for node in run.sim.drives}
    assert c.not_disabled == {}
