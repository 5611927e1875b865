"""Bring-up: NMT reset and start, SDO configuration, all six drives to OPERATION ENABLED
in cyclic synchronous position mode."""

import struct

import can
import pytest

from firmware_sim.drive import MotorModel
from usrt.control import ActuationModule, Phase
from usrt.control.cia402 import STATES, SW_SYNCHRONISED
from usrt.errors import BringUpError

from hil_rig import faults, needs_vcan0


def bring_up_and_enable(run):
    run.bring_up()
    c = run.controller
    while c.phase is Phase.ENABLE:
        assert c.step()
        run.sim.poll()
        run.sim.advance(c.period)
    return c


def check_enabled(run):
    c = bring_up_and_enable(run)
    assert c.phase is Phase.APPROACH and c.fault is None
    for node, drive in run.sim.drives.items():
        assert drive.node.nmt.state == "OPERATIONAL"
        assert drive.sm.state == "OPERATION ENABLED"
        # what the master wrote, read back from the drive's own object dictionary
        assert drive.node.sdo[0x6060].raw == 8
        assert drive.node.sdo[0x6061].raw == 8
        assert drive.node.sdo[0x1017].raw == run.module.can.heartbeat_ms
        assert drive.node.sdo[0x60C2][1].raw == 4 and drive.node.sdo[0x60C2][2].raw == -3  # 4 ms
        assert drive.node.sdo[0x605A].raw == 6
        rpdo = [drive.node.sdo[0x1600][k].raw for k in range(drive.node.sdo[0x1600][0].raw + 1)]
        tpdo = [drive.node.sdo[0x1A00][k].raw for k in range(drive.node.sdo[0x1A00][0].raw + 1)]
        assert rpdo == [3, 0x60400010, 0x607A0020, 0x60B20010]
        assert tpdo == [3, 0x60410010, 0x60640020, 0x60770010]
        assert drive.node.sdo[0x1400][2].raw == 1 and drive.node.sdo[0x1800][2].raw == 1  # synchronous
    # three transitions, each seen in the TPDO two cycles after its controlword went out; the last
    # waits until the drive is synchronised (most of its first SYNC intervals on time: five)
    assert len(c.log) == 8
    assert all(drive.node.sdo[0x6041].raw & SW_SYNCHRONISED for drive in run.sim.drives.values())
    return c


def test_all_six_drives_reach_operation_enabled_in_csp(make_run):
    check_enabled(make_run())


def test_sequencer_follows_cia402_path(make_run):
    run = make_run()
    c = bring_up_and_enable(run)
    names = [STATES[state[0]] for state in c.log.column("state")]
    words = [cw[0] for cw in c.log.column("controlword")]
    # each state visited once, in order; each controlword answers the state the drive reported
    seen = [n for k, n in enumerate(names) if k == 0 or names[k - 1] != n]
    assert seen == ["SWITCH ON DISABLED", "READY TO SWITCH ON", "SWITCHED ON", "OPERATION ENABLED"]
    command = {"SWITCH ON DISABLED": 0x06, "READY TO SWITCH ON": 0x07, "SWITCHED ON": 0x0F, "OPERATION ENABLED": 0x0F}
    assert words == [command[n] for n in names]


def test_a_missing_drive_is_named(make_run):
    module = ActuationModule().validate()
    module.motors[3].node_id = 42
    run = make_run(module=module, faults=faults("silent=42@0"))  # node 42 says nothing, not even its boot-up
    with pytest.raises(BringUpError, match="no boot-up from node 42") as e:
        run.bring_up()
    assert e.value.node == 42


def test_an_encoder_mismatch_is_named(make_run):
    run = make_run(motor_model={n: MotorModel(counts_per_rev=8192 if n == 2 else 4096) for n in range(1, 7)})
    with pytest.raises(BringUpError, match=r"node 2 \(m2\): its encoder has 8192/1 counts per revolution"):
        run.bring_up()


def test_a_drive_refusing_a_transition_is_named(make_run):
    run = make_run(faults=faults("refuse=4:OPERATION ENABLED"))
    c = bring_up_and_enable(run)
    while c.step():
        run.sim.poll()
        run.sim.advance(c.period)
    assert c.fault.node == 4
    assert "did not reach OPERATION ENABLED" in c.fault.reason and "SWITCHED ON" in c.fault.reason
    assert c.fault.t == pytest.approx(run.module.can.enable_timeout_s, abs=2 * c.period)
    # the others were enabled: quick-stopped, then disabled; the quick stop takes drive 4 from
    # SWITCHED ON to SWITCH ON DISABLED at once (transition 10)
    assert set(run.sim.states().values()) == {"SWITCH ON DISABLED"}
    phases = [row[2] for row in c.log.cycles]
    stopped_at = phases.index("stopping")
    assert c.log.cycles[stopped_at + 2][8][3] == STATES.index("SWITCH ON DISABLED")


def test_pdo_frames_carry_the_mapped_layout(make_run):
    run = make_run()
    c = bring_up_and_enable(run)
    # an RPDO as the drive latched it: controlword, target, torque offset, little-endian
    drive = run.sim.drives[1]
    assert len(drive.latched) == 8
    cw, target, torque = struct.unpack("<Hih", drive.latched)
    assert (cw, target, torque) == (0x0F, c.last_sent[0], 0)


@pytest.mark.wall_clock  # on the one kernel vcan0, which the CLI's vcan0 test also uses: never at once
@needs_vcan0
def test_bring_up_on_socketcan_vcan0(make_run):
    check_enabled(make_run(interface="socketcan", channel="vcan0"))


def deaf_to(run, node, index, count):
    """The simulated node ignores its first ``count`` SDO requests for ``index`` (as a
    drive on a loaded bus or a busy host may not answer in time); returns the list of
    the requests it saw for it, answered or not."""
    sim = run.sim.module
    seen, handle = [], sim.handle

    def handle_unless_deaf(msg):
        if msg.arbitration_id == 0x600 + node and int.from_bytes(msg.data[1:3], "little") == index:
            seen.append(bytes(msg.data))
            if len(seen) <= count:
                return
        handle(msg)

    sim.handle = handle_unless_deaf
    return seen


@pytest.mark.parametrize("lost, up", [(2, True), (3, False)])
def test_a_bring_up_sdo_without_an_answer_is_sent_again(make_run, lost, up):
    module = ActuationModule().validate()
    module.can.sdo_timeout_s, module.can.sdo_retries = 0.05, 2
    run = make_run(module=module)
    seen = deaf_to(run, 3, 0x6060, lost)
    if up:
        check_enabled(run)
        assert len(seen) == 3 and len(set(seen)) == 1  # the same write, three times
        return
    with pytest.raises(BringUpError, match=r"node 3 \(m3\): SDO write of 8 to 0x6060 modes of operation failed: No SDO "
                                           r"response received \(3 tries of 0.05 s; \[can\] sdo_timeout_s, "
                                           r"sdo_retries\)") as e:
        run.bring_up()
    assert e.value.node == 3 and len(seen) == 3


def test_an_sdo_abort_is_not_sent_again(make_run):
    """An abort is the drive's answer: the bring-up ends at the first, naming it."""
    run = make_run()
    sim = run.sim.module
    seen, handle = [], sim.handle

    def abort_0x6060(msg):
        if msg.arbitration_id == 0x603 and int.from_bytes(msg.data[1:3], "little") == 0x6060:
            seen.append(msg)
            sim.bus.send(can.Message(arbitration_id=0x583, is_extended_id=False,
                                         data=bytes([0x80]) + msg.data[1:4] + (0x06090030).to_bytes(4, "little")))
            return
        handle(msg)

    sim.handle = abort_0x6060
    with pytest.raises(BringUpError, match=r"node 3 \(m3\): SDO write of 8 to 0x6060 modes of operation failed: .*"
                                           r"0x06090030") as e:
        run.bring_up()
    assert e.value.node == 3 and len(seen) == 1
