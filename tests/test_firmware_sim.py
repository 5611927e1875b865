"""The simulated drive on its own: the CiA 402 state machine against canopen's tables,
the motor and its position loop against closed forms, heartbeats on module time, and
the fault specs."""

import math

import can
import numpy as np
import pytest
from canopen.profiles.p402 import State402

from firmware_sim import ConstantLoad, FaultPlan, MotorModel, SimulatedModule, TorqueProfile
from firmware_sim.cia402_drive import Cia402StateMachine
from usrt.control import cia402
from usrt.errors import InputError


@pytest.fixture
def module():
    bus = can.Bus(interface="virtual", channel="usrt-fw-unit")
    sim = SimulatedModule(bus, [1])
    yield sim
    sim.shutdown()
    bus.shutdown()


def machine_in(state):
    sm = Cia402StateMachine()
    sm.state = state
    return sm


COMMANDED = sorted((k, v) for k, v in State402.TRANSITIONTABLE.items()
                   if k[0] not in ("START", "NOT READY TO SWITCH ON", "FAULT REACTION ACTIVE"))  # not automatic


@pytest.mark.parametrize("transition, controlword", COMMANDED)
def test_every_cia402_transition(transition, controlword):
    start, end = transition
    sm = machine_in(start)
    assert sm.command(controlword) == end


@pytest.mark.parametrize("state", cia402.STATES)
@pytest.mark.parametrize("following_error", [False, True])
def test_statusword_decodes_to_its_state(state, following_error):
    sm = machine_in(state)
    sm.following_error = following_error
    word = sm.statusword()
    assert cia402.state_of(word) == state
    assert bool(word & (1 << 13)) == following_error


@pytest.mark.parametrize("state", ["SWITCH ON DISABLED", "READY TO SWITCH ON", "SWITCHED ON", "QUICK STOP ACTIVE",
                                   "FAULT", "OPERATION ENABLED"])
def test_the_sequencer_enables_from_every_state(state):
    sm = machine_in(state)
    controlword = 0
    for _ in range(6):
        controlword = cia402.controlword_towards_enabled(sm.state, controlword)
        sm.command(controlword)
    assert sm.state == "OPERATION ENABLED"


def test_a_refused_state_is_never_entered():
    sm = Cia402StateMachine(refuse=["OPERATION ENABLED"])
    sm.boot()
    controlword = 0
    for _ in range(10):
        controlword = cia402.controlword_towards_enabled(sm.state, controlword)
        sm.command(controlword)
    assert sm.state == "SWITCHED ON"


def enabled_drive(module):
    d = module.drives[1]
    d.sm.state = "OPERATION ENABLED"
    d.mode = cia402.MODE_CSP
    return d


def test_position_loop_step_response_is_critically_damped(module):
    d = enabled_drive(module)
    d.motor.viscous_friction = 0.0
    step = 0.01  # rad: far from the torque limit
    d._ref_from = d._ref_to = step
    d._segment_t = d.period  # the reference is at the target already
    w = 2 * math.pi * d.motor.bandwidth_hz
    for t in (0.002, 0.005, 0.01, 0.02):
        d.advance(t - d.now)
        exact = step * (1 - (1 + w * t) * math.exp(-w * t))  # zeta = 1
        # the loop runs at 2 kHz (w h = 0.13): a few per cent from the continuous response
        assert d.theta == pytest.approx(exact, abs=0.05 * step)


def test_quick_stop_ramps_to_rest_at_the_deceleration(module):
    d = enabled_drive(module)
    speed = 50.0  # rad/s
    d._ref_from, d._ref_to, d._ref_rate = 0.0, speed * d.period, speed
    d.theta, d.omega = 0.0, speed
    d.advance(0.002)
    d.sm.state = "QUICK STOP ACTIVE"
    d._ref_to = d._reference_at_stop()
    start, decel = d._ref_to, d.qs_decel
    d.advance(speed / decel + 0.1)
    assert d._ref_rate == 0.0
    # v^2 / 2a, less the half substep the discrete ramp takes off (it decelerates first)
    h = d.h
    assert d._ref_to - start == pytest.approx(speed ** 2 / (2 * decel) - speed * h / 2, abs=2 * decel * h * h)
    assert d.theta == pytest.approx(d._ref_to, abs=2 * d.rad_per_count)


def test_a_quick_stop_reports_rest_then_disable_voltage_brakes(module):
    """Under a cable load: the quick stop ramps down with bit 10 clear, holds at rest with
    it set (still powered, the motor holding the load), and Disable Voltage (transition
    12) takes the power off: no torque, the brake holds the shaft where it stopped."""
    d = enabled_drive(module)
    d.load = ConstantLoad(0.3)
    speed = 50.0
    d._ref_from, d._ref_to, d._ref_rate = 0.0, speed * d.period, speed
    d.theta, d.omega = 0.0, speed
    d.node.sdo[0x6085].raw = round(2000.0 / d.rad_per_count)  # 2000 rad/s^2
    d.advance(0.002)
    d.node.sdo[0x6040].raw = cia402.CW_QUICK_STOP
    assert d.sm.state == "QUICK STOP ACTIVE" and d.energised
    d.advance(0.5 * speed / d.qs_decel)
    assert not d.sm.statusword() & cia402.SW_TARGET_REACHED and d.omega > 1.0
    d.advance(speed / d.qs_decel + 0.1)
    assert d.sm.statusword() & cia402.SW_TARGET_REACHED and d.energised
    assert d.tau == pytest.approx(-0.3, rel=0.05)  # holding the load
    d.node.sdo[0x6040].raw = cia402.CW_DISABLE_VOLTAGE
    assert d.sm.state == "SWITCH ON DISABLED" and not d.energised
    assert d.tau == 0.0 and d.omega == 0.0 and d.torque_per_mille() == 0
    stopped = d.theta
    d.advance(0.5)
    assert d.theta == stopped and d.tau == 0.0
    assert not d.sm.statusword() & cia402.SW_TARGET_REACHED and not d.sm.statusword() & cia402.SW_VOLTAGE_ENABLED


def test_the_brake_holds_when_disabled(module):
    d = module.drives[1]
    d.load = TorqueProfile([0.0, 1.0], [0.3, 0.3])
    d.advance(0.5)
    assert d.theta == 0.0 and d.omega == 0.0


def test_heartbeats_fall_due_on_module_time():
    a = can.Bus(interface="virtual", channel="usrt-fw-hb")
    b = can.Bus(interface="virtual", channel="usrt-fw-hb")
    try:
        sim = SimulatedModule(a, [7])
        while b.recv(0) is not None:  # the boot-up
            pass
        sim.drives[7].node.sdo[0x1017].raw = 100  # ms: the first heartbeat goes at once
        for _ in range(88):  # 0.352 s in 4 ms cycles
            sim.advance(0.004)
        frames = []
        while (m := b.recv(0)) is not None:
            frames.append(m)
        assert [m.arbitration_id for m in frames] == [0x707] * 4  # at 0, 0.1, 0.2 and 0.3 s
        assert all(m.data == bytearray([127]) for m in frames)  # PRE-OPERATIONAL
        sim.shutdown()
    finally:
        a.shutdown()
        b.shutdown()


def test_torque_profile_interpolates():
    t = np.linspace(0, 1, 11)
    y = np.sin(3 * t)
    p = TorqueProfile(t, y, t_offset=2.0)
    probe = np.linspace(1.5, 3.5, 57)
    assert [p(0, 0, x) for x in probe] == pytest.approx(np.interp(probe - 2.0, t, y))
    with pytest.raises(ValueError, match="increase strictly"):
        TorqueProfile([0, 0], [1, 1])


@pytest.mark.parametrize("spec, message", [
    ("drop=1.5", "the fraction must be in"),
    ("silent=3", "expected NODE@TIME"),
    ("silent=200@1", "not in 1..127"),
    ("emcy=2@0.1:meltdown", "is not one of"),
    ("refuse=2:ASLEEP", "is not a CiA 402 state"),
    ("jam=1", "unknown fault kind"),
    ("interpolation=2:1", "the interpolation period must be in 1 us .. 255 ms"),
    ("sync-deaf=3", "expected NODE@TIME"),
    ("boot=3:-1", "must be >= 0 s"),
    ("drop", "expected KIND=VALUE"),
])
def test_bad_fault_specs_are_named(spec, message):
    with pytest.raises(InputError, match=message) as e:
        FaultPlan().add(spec)
    assert repr(spec) in str(e.value)


def test_encoder_resolution_is_the_drives(module):
    d = module.drives[1]
    assert d.node.sdo[0x608F][1].raw == MotorModel().counts_per_rev


@pytest.fixture
def drive_and_ear():
    """One drive in NMT OPERATIONAL, CSP, 0x60C2 = 4 ms, SWITCHED ON; and a listener."""
    a = can.Bus(interface="virtual", channel="usrt-fw-sync")
    b = can.Bus(interface="virtual", channel="usrt-fw-sync")
    sim = SimulatedModule(a, [1])
    d = sim.drives[1]
    d.node.nmt.send_command(0x01)
    d.node.sdo[0x6060].raw = cia402.MODE_CSP
    d.node.sdo[0x60C2][1].raw, d.node.sdo[0x60C2][2].raw = 4, -3
    d.sm.state = "SWITCHED ON"
    while b.recv(0) is not None:
        pass
    yield d, b
    sim.shutdown()
    a.shutdown()
    b.shutdown()


def syncs(d, period, n):
    for _ in range(n):
        d.now += period
        d.on_sync(d.now)


def emcys(ear):
    frames = []
    while (m := ear.recv(0)) is not None:
        if m.arbitration_id == 0x81:
            frames.append(bytes(m.data))
    return frames


def test_csp_enables_only_synchronised_to_its_interpolation_period(drive_and_ear):
    """SYNC every 2 ms against a 0x60C2 of 4 ms: Enable Operation is held back until a
    window of SYNCs is in, then refused with EMCY 0x6320 (the measured period, us, in its
    data) and the warning bit; SYNC at 4 ms: bit 8, and the drive enables, bit 12 set."""
    d, ear = drive_and_ear
    syncs(d, 0.002, 3)
    d.node.sdo[0x6040].raw = cia402.CW_ENABLE_OPERATION
    assert d.sm.state == "SWITCHED ON" and emcys(ear) == []  # too few SYNCs to judge: it waits
    syncs(d, 0.002, 6)
    d.node.sdo[0x6040].raw = cia402.CW_ENABLE_OPERATION
    sw = d.sm.statusword()
    assert d.sm.state == "SWITCHED ON" and sw & cia402.SW_WARNING and not sw & cia402.SW_SYNCHRONISED
    (frame,) = emcys(ear)
    assert int.from_bytes(frame[:2], "little") == 0x6320 and int.from_bytes(frame[3:7], "little") == 2000
    d.node.sdo[0x6040].raw = cia402.CW_ENABLE_OPERATION
    assert emcys(ear) == []  # said once
    syncs(d, 0.004, 5)  # five of the last eight on time: synchronised
    sw = d.sm.statusword()
    assert sw & cia402.SW_SYNCHRONISED and not sw & cia402.SW_FOLLOWS_TARGET  # not enabled yet
    d.node.sdo[0x6040].raw = cia402.CW_ENABLE_OPERATION
    sw = d.sm.statusword()
    assert d.sm.state == "OPERATION ENABLED" and sw & cia402.SW_FOLLOWS_TARGET and not sw & cia402.SW_WARNING


def test_a_late_sync_and_its_burst_keep_the_drive_synchronised(drive_and_ear):
    d, _ = drive_and_ear
    syncs(d, 0.004, 9)
    d.node.sdo[0x6040].raw = cia402.CW_ENABLE_OPERATION
    for late, early in ((0.0095, 0.0005), (0.011, 0.001)):  # python-can's thread after a stall
        syncs(d, late, 1)
        syncs(d, early, 1)
        syncs(d, 0.004, 2)
    assert d.sm.statusword() & cia402.SW_FOLLOWS_TARGET
    for _ in range(4):  # a stalled host: every interval off, early and late, the period kept on average
        syncs(d, 0.0035, 1)
        syncs(d, 0.0045, 1)
    assert d.sm.statusword() & cia402.SW_FOLLOWS_TARGET
    syncs(d, 0.002, 8)  # every interval off: the period has changed
    assert not d.sm.statusword() & (cia402.SW_SYNCHRONISED | cia402.SW_FOLLOWS_TARGET)


def test_the_sync_loss_alarm_faults_the_drive_after_its_timeout(drive_and_ear):
    d, ear = drive_and_ear
    d.node.sdo[cia402.SYNC_LOSS_TIMEOUT].raw = 20  # ms
    syncs(d, 0.004, 9)
    d.node.sdo[0x6040].raw = cia402.CW_ENABLE_OPERATION
    last = d.now
    d.advance(0.019)
    assert d.sm.state == "OPERATION ENABLED"
    d.advance(0.002)
    assert d.sm.state == "FAULT" and not d.energised and d.error_code == 0x8700
    assert abs(d.now - (last + 0.021)) < 1e-9
    (frame,) = emcys(ear)
    assert int.from_bytes(frame[:2], "little") == 0x8700


def test_outside_csp_bit_12_stays_clear(drive_and_ear):
    d, _ = drive_and_ear
    d.node.sdo[0x6060].raw = 1  # profile position: the drive does not gate it on the SYNC
    d.node.sdo[0x6040].raw = cia402.CW_ENABLE_OPERATION
    assert d.sm.state == "OPERATION ENABLED" and not d.sm.statusword() & cia402.SW_FOLLOWS_TARGET
