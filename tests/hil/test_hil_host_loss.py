"""A master that hangs or dies leaves no drive energised: the master's heartbeat comes from
its control loop, the drives consume it (0x1016) and take their abort connection option
(0x6007) when it stops -- a loop that blocks in a callback while the SYNC goes on (as the
kernel's broadcast manager sends it on SocketCAN), a process killed mid-stream, a master
that dies while the end of the run secures the drives in NMT PRE-OPERATIONAL. And an
error frame whose identifier is the SYNC's is no SYNC to the drives."""

import os
import threading
import time

import can
import pytest

from firmware_sim import SimulatedModule
from usrt.control import Controller, Phase
from usrt.control.runners import run_realtime
from usrt.control.sync import PeriodicSync
from usrt.errors import BringUpError

from helpers import RT_PRIORITY
from hil_rig import assert_left_de_energised, at_stream_cycle, patient_module, smooth_move

CONSUMER_S = 10 / 250.0   # the default: 10 cycles of the default 250 Hz, 40 ms (0x1016 in whole ms)
SUBSTEP_S = 1 / 2000.0    # the simulated drives' loop: a reaction falls on one of its steps


@pytest.fixture
def make_run(make_run):
    """conftest's, on a patient module (these tests stop the master, not the bring-up)."""
    return lambda module=None, **kw: make_run(module=module or patient_module(), **kw)


def streaming(run, cycles=20):
    """Bring up and step the run in lockstep into the stream; the module (returned, the
    SimulatedModule) has just read the last cycle's frames (its heartbeat among them) and
    not yet advanced."""
    run.bring_up()
    c, sim = run.controller, run.sim.module
    while True:
        c.step()
        sim.poll()
        if c.phase is Phase.STREAM and c.cycle - c.phase_start >= cycles:
            break
        sim.advance(c.period)
    assert set(sim.states().values()) == {"OPERATION ENABLED"}
    return c, sim


def left_enabled_at(sim, seconds, dt=SUBSTEP_S):
    """Advance the module by ``dt`` up to ``seconds``, nothing more coming from the master;
    per drive, the module time (from now) and the state at which it left OPERATION
    ENABLED."""
    start, seen = sim.now, {}
    while sim.now - start < seconds - 1e-12:
        sim.poll()
        sim.advance(dt)
        for key, d in sim.drives.items():
            if key not in seen and d.sm.state != "OPERATION ENABLED":
                seen[key] = (sim.now - start, d.sm.state)
    return seen


def emcy_codes(bus):
    """(node, EMCY code) of every EMCY waiting on ``bus``."""
    codes = []
    while (m := bus.recv(0)) is not None:
        if 0x081 <= m.arbitration_id <= 0x0FF and not m.is_error_frame and len(m.data) == 8:
            codes.append((m.arbitration_id - 0x80, int.from_bytes(m.data[:2], "little")))
    return sorted(codes)


@pytest.mark.parametrize("reaction, first, option", [("disable-voltage", "SWITCH ON DISABLED", 6),
                                                     ("quick-stop", "QUICK STOP ACTIVE", 2)])
def test_the_bring_up_writes_and_reads_back_the_consumer_and_the_abort_option(make_run, reaction, first, option):
    module = patient_module()
    module.can.host_node_id, module.can.host_heartbeat_timeout_cycles, module.can.host_loss_reaction = 100, 7, reaction
    run = make_run(module=module)
    run.bring_up()
    code = {"disable-voltage": 2, "quick-stop": 3}[reaction]
    for d in run.sim.drives.values():
        assert d.node.sdo[0x1016][1].raw == 100 << 16 | 28  # node 100, 7 cycles of 4 ms
        assert d.node.sdo[0x6007].raw == code and d.node.sdo[0x605A].raw == option
    assert run.controller.host_loss_monitored == {n: True for n in range(1, 7)}


def test_a_dual_axis_drive_takes_the_abort_option_on_each_axis(make_run):
    module = patient_module()
    for i, m in enumerate(module.motors):
        m.node_id, m.axis = 1 + i // 2, 1 + i % 2
    module.can.host_loss_reaction = "quick-stop"
    run = make_run(module=module.validate())
    run.bring_up()
    for node in (1, 2, 3):
        d = run.sim.drive(node, 2)
        assert d.node.sdo[0x6807].raw == 3 and d.node.sdo[0x6007].raw == 3
        assert d.node.sdo[0x1016][1].raw == 127 << 16 | 40
    assert run.controller.host_loss_monitored == {1: True, 2: True, 3: True}


def test_a_consumer_the_drive_does_not_hold_is_refused(make_run):
    """Drive 3 reads back another consumer time than was written: the bring-up names it
    and leaves every drive disabled."""
    run = make_run()
    run.sim.drive(3).node.add_read_callback(lambda index, subindex, od: 0 if (index, subindex) == (0x1016, 1) else None)
    with pytest.raises(BringUpError, match=r"node 3 \(m3\): its heartbeat consumer time 0x1016 sub 1 holds 0x0 "
                                           r"after 0x7f0028 was written") as e:
        run.bring_up()
    assert e.value.node == 3
    assert set(run.sim.states().values()) == {"SWITCH ON DISABLED"}


@pytest.mark.parametrize("reaction, path", [("disable-voltage", ["SWITCH ON DISABLED"]),
                                            ("quick-stop", ["QUICK STOP ACTIVE", "SWITCH ON DISABLED"])])
def test_a_hung_loop_stops_the_heartbeat_and_every_drive_reacts_in_lockstep(make_run, reaction, path):
    """A callback blocks mid-stream while the drives' time goes on: the heartbeat stops
    with the loop, and each drive takes its 0x6007 reaction at the consumer time after the
    last one (within a step of its loop), sends EMCY 0x8130 and goes to NMT
    PRE-OPERATIONAL; a quick stop (0x605A 2) ends in SWITCH ON DISABLED, here at once: the
    drives held their last target through the hang. When the loop comes back it reads
    the EMCYs and ends the run with every drive de-energised."""
    module = patient_module()
    module.can.host_loss_reaction = reaction
    run = make_run(module=module)
    seen, after, passed = {}, {}, {}

    def hang(c):
        sim, beats = run.sim.module, c.heartbeat.sent
        sim.poll()  # this cycle's frames, its heartbeat the last
        assert set(sim.states().values()) == {"OPERATION ENABLED"}
        for key, d in sim.drives.items():  # the states each drive passes through from here
            passed[key] = []
            d._apply = lambda before, target, apply=d._apply, d=d, key=key: (passed[key].append(d.sm.state),
                                                                             apply(before, target))
        seen.update(left_enabled_at(sim, 4 * CONSUMER_S))
        after.update({key: (d.sm.state, d.node.nmt.state) for key, d in sim.drives.items()})
        for d in sim.drives.values():
            del d._apply
        assert c.heartbeat.sent == beats

    report = run.run(on_cycle=at_stream_cycle(20, hang))
    assert set(seen) == set(run.sim.drives) and passed == {key: path for key in run.sim.drives}
    for key, (t, state) in seen.items():
        assert CONSUMER_S - 1e-9 <= t <= CONSUMER_S + SUBSTEP_S + 1e-9, (key, t, state)
    assert after == {key: ("SWITCH ON DISABLED", "PRE-OPERATIONAL") for key in run.sim.drives}
    c = run.controller
    assert report.fault.reason.startswith("EMCY 0x8130 (heartbeat or life guard error)")
    assert sorted((d.motor.node_id, code) for _, d, code, _, _ in c.emcy_log) == [(n, 0x8130) for n in range(1, 7)]
    assert c.not_disabled == {}
    assert_left_de_energised(run)


def test_a_killed_master_leaves_every_drive_de_energised(make_run):
    """The process dies mid-stream (SIGKILL): no finish(), no frame more -- no SYNC, no
    heartbeat. Every drive reacts at the consumer time, EMCY 0x8130, and is in
    PRE-OPERATIONAL before its SYNC loss timeout (100 ms) could act: no EMCY 0x8700."""
    run = make_run()
    c, sim = streaming(run)
    seen = left_enabled_at(sim, 0.2)
    assert {key: state for key, (t, state) in seen.items()} == {key: "SWITCH ON DISABLED" for key in sim.drives}
    assert all(CONSUMER_S - 1e-9 <= t <= CONSUMER_S + SUBSTEP_S + 1e-9 for t, _ in seen.values()), seen
    for d in sim.drives.values():
        assert not d.energised and d.tau == 0.0 and d.node.nmt.state == "PRE-OPERATIONAL"
    assert emcy_codes(c.bus) == [(n, 0x8130) for n in range(1, 7)]


class DyingBus:
    """The master's bus of a process that dies once its NMT command has gone out: every
    frame after it is lost (nothing reaches the bus, nothing is raised)."""

    def __init__(self, bus):
        self._bus, self.dead, self.lost = bus, False, 0

    def send(self, msg, timeout=None):
        if self.dead:
            self.lost += 1
            return
        self._bus.send(msg, timeout)
        self.dead = msg.arbitration_id == 0

    def __getattr__(self, name):
        return getattr(self._bus, name)


def test_a_master_that_dies_as_the_run_ends_leaves_no_drive_enabled(make_run, monkeypatch):
    """The cycles were cut short mid-stream (no drive confirmed disabled) and the master
    dies right after finish() has put every node in PRE-OPERATIONAL, before its SDO
    securing reaches any drive. Old: PRE-OPERATIONAL switched the drives' SYNC loss alarm
    off, nothing else watched the master, and every drive stayed OPERATION ENABLED. Now
    their heartbeat consumers, running in PRE-OPERATIONAL, see the master's heartbeat stop
    and each drive disables itself at the consumer time."""
    monkeypatch.setattr("usrt.control.controller.SECURE_SDO_TIMEOUT", 0.002)  # the dead master's wait
    run = make_run()
    c, sim = streaming(run)
    sim.advance(c.period)
    c.bus = c.network.bus = c.heartbeat.bus = dying = DyingBus(c.bus)
    run.finish()
    assert dying.dead and dying.lost > 0
    assert {(d.sm.state, d.node.nmt.state) for d in sim.drives.values()} == {("OPERATION ENABLED", "PRE-OPERATIONAL")}
    seen = left_enabled_at(sim, 0.2)
    assert {key: state for key, (t, state) in seen.items()} == {key: "SWITCH ON DISABLED" for key in sim.drives}
    # the last heartbeat went out as finish() began, with the module at the time it is now
    assert all(CONSUMER_S - 1e-9 <= t <= CONSUMER_S + SUBSTEP_S + 1e-9 for t, _ in seen.values()), seen


def test_after_a_normal_end_the_consumers_are_off(make_run):
    """Every drive confirmed disabled: the end of the run turns their consumers off, so
    the master's heartbeat ending with it is no heartbeat error."""
    run = make_run()
    report = run.run()
    assert report.fault is None and run.controller.phase is Phase.DONE
    assert_left_de_energised(run)
    sim = run.sim.module
    assert {d.node.sdo[0x1016][1].raw & 0xFFFF for d in sim.drives.values()} == {0}
    left_enabled_at(sim, 0.2)
    assert [d.host_losses for d in sim.drives.values()] == [[]] * 6 and emcy_codes(run.ear.bus) == []


def test_an_error_frame_0x080_is_no_sync_to_the_drives(make_run):
    """SocketCAN's error frame of class 0x080 (a bus error) has the SYNC's identifier. Old:
    each was a SYNC to the simulated drives (a TPDO and the latched RPDO applied a period
    early). Now a drive counts exactly the SYNCs the controller sent."""
    run = make_run()
    channel = run.config["channel"]

    def error_frames(c):
        bus = can.Bus(interface="virtual", channel=channel)
        for _ in range(3):
            bus.send(can.Message(arbitration_id=0x080, is_error_frame=True, is_extended_id=False, data=bytes(8)))
        bus.send(can.Message(arbitration_id=0x080, is_remote_frame=True, is_extended_id=False))
        bus.send(can.Message(arbitration_id=0x080, is_extended_id=True))
        bus.shutdown()

    report = run.run(on_cycle=at_stream_cycle(20, error_frames))
    c = run.controller
    assert report.fault is None and c.phase is Phase.DONE and c.error_frames == 3
    assert {d.syncs for d in run.sim.drives.values()} == {c.syncs}
    assert_left_de_energised(run)


@pytest.mark.wall_clock
def test_in_real_time_a_hung_loop_is_met_by_every_drive_while_the_sync_goes_on(make_run):
    """The drives on their own thread, on the wall clock, as real ones; python-can's thread
    sends the SYNC, as the kernel's broadcast manager does on SocketCAN: a callback that
    blocks stops the loop but not the SYNC, so the drives stay synchronised -- and each
    takes its reaction at the consumer time after the last heartbeat, by its own clock,
    within the hang; back, the loop reads the EMCYs and stops the run."""
    channel = f"usrt-test-{os.getpid()}-hung-realtime"
    device, master = can.Bus(interface="virtual", channel=channel), can.Bus(interface="virtual", channel=channel)
    sim = SimulatedModule(device, range(1, 7))
    stop = threading.Event()
    thread = threading.Thread(target=sim.serve_forever, args=(stop,), daemon=True)
    thread.start()
    module = patient_module()
    c = Controller(module, master, smooth_move(module), keep_log=True)
    sync = PeriodicSync(master, c.period)
    hung = {}

    def hang(c):
        hung["syncs"], hung["beats"] = sync.count, c.heartbeat.sent
        deadline = time.monotonic() + 1.0
        while time.monotonic() < deadline and any(d.sm.state == "OPERATION ENABLED" for d in sim.drives.values()):
            time.sleep(0.002)
        time.sleep(2 * CONSUMER_S)
        hung["states"] = sim.states()
        hung["syncs"] = sync.count - hung["syncs"]
        hung["beats"] = c.heartbeat.sent - hung["beats"]

    try:
        c.bring_up()
        report = run_realtime(c, None, at_stream_cycle(20, hang), sync=sync, priority=RT_PRIORITY, wired=False)
        c.finish()
    finally:
        stop.set()
        thread.join()
        sim.shutdown()
        master.shutdown()
        device.shutdown()
    assert hung["states"] == {n: "SWITCH ON DISABLED" for n in range(1, 7)} and hung["beats"] == 0
    assert hung["syncs"] >= CONSUMER_S / c.period  # the SYNC went on through the hang
    for d in sim.drives.values():
        heard, at = d.host_losses[0]  # (the end of the run may have had one more, its drive disabled)
        assert at - heard == pytest.approx(CONSUMER_S, abs=SUBSTEP_S + 1e-9)
    assert report.fault.reason.startswith("EMCY 0x8130 (heartbeat or life guard error)")
    assert c.not_disabled == {} and {d.sm.state for d in sim.drives.values()} == {"SWITCH ON DISABLED"}


def test_a_drive_without_the_objects_is_run_without(make_run):
    """A node whose dictionary lacks 0x1016 and 0x6007 (the SDO aborts: no such object) is
    brought up and streamed as before, and named as unwatched."""
    run = make_run()
    for node in (2, 5):
        local = run.sim.drive(node).node
        del local.object_dictionary[0x1016], local.object_dictionary[0x6007]
    report = run.run()
    assert report.fault is None and run.controller.phase is Phase.DONE
    assert run.controller.host_loss_monitored == {n: n not in (2, 5) for n in range(1, 7)}
    assert_left_de_energised(run)


@pytest.mark.wall_clock
def test_securing_a_drive_that_does_not_answer_keeps_the_heartbeat_going(make_run):
    """A securing SDO that gets no answer is tried again; the master's heartbeat goes out
    before each try. Old: a try waited 0.1 s, so one silent drive let every drive's 40 ms
    consumer lapse (each healthy drive disabled its voltage instead of taking the quick
    stop sent to it). Now a try waits at most half the consumer time, as many tries as
    keep the whole wait."""
    run = make_run()
    c, sim = streaming(run)  # the module is not polled now: no SDO is answered
    beats, beat = [], c.heartbeat.beat

    def timed_beat():
        beats.append(time.monotonic())
        beat()

    c.heartbeat.beat = timed_beat
    started = time.monotonic()
    assert c._sdo(c.drives[2], 0x6041) is None
    waited = time.monotonic() - started
    gaps = [b - a for a, b in zip([started] + beats, beats + [started + waited])]
    assert len(beats) == (c.settings.sdo_retries + 1) * 5  # 0.1 s tries cut into 20 ms ones
    assert max(gaps) < CONSUMER_S, gaps
    assert waited >= (c.settings.sdo_retries + 1) * 0.1 - 0.01
