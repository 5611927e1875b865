"""What real drives do, injected into the simulated ones, and surfaced by the controller
with the drive and the reason: an interpolation period the drive keeps against what
was written, a drive that stops hearing SYNC (its SYNC loss alarm, EMCY 0x8700), a
drive that is slow to boot."""

import pytest

from usrt.control import ActuationModule, Phase
from usrt.control.cia402 import SYNC_LOSS_TIMEOUT
from usrt.errors import BringUpError

from hil_rig import assert_left_de_energised, faults


def test_an_interpolation_period_the_drive_keeps_is_refused_at_bring_up(make_run):
    run = make_run(faults=faults("interpolation=2:0.002"))
    with pytest.raises(BringUpError, match=r"node 2 \(m2\): it holds an interpolation period 0x60C2 of 2 ms after "
                                           r"4 ms was written; the SYNC period is 4 ms and CSP needs them equal") as e:
        run.bring_up()
    assert e.value.node == 2
    assert {d.sm.state for d in run.sim.drives.values()} == {"SWITCH ON DISABLED"}
    assert {d.node.nmt.state for d in run.sim.drives.values()} == {"PRE-OPERATIONAL"}


def test_the_sync_loss_timeout_is_set_on_every_drive(make_run):
    module = ActuationModule().validate()
    module.can.sync_loss_ms = 40
    run = make_run(module=module)
    run.bring_up()
    assert {d.node.sdo[SYNC_LOSS_TIMEOUT].raw for d in run.sim.drives.values()} == {40}
    assert run.controller.sync_loss_monitored == {n: True for n in range(1, 7)}


@pytest.mark.parametrize("tpdo_timeout", [50, 3])
def test_a_drive_that_stops_hearing_sync_raises_its_sync_loss_alarm(make_run, tmp_path, tpdo_timeout):
    """Drive 5 hears no SYNC from 0.3 s: it sends no TPDO and takes no RPDO; after its SYNC
    loss timeout (20 ms here) it faults with EMCY 0x8700, braked. With a long TPDO
    timeout the EMCY is what stops the run; with the default 3 cycles the stale TPDO
    comes first, and the drive, which the quick stop cannot reach, ends in FAULT on its
    own alarm -- the EMCY is in the log either way."""
    module = ActuationModule().validate()
    module.can.sync_loss_ms, module.can.tpdo_timeout_cycles = 20, tpdo_timeout
    run = make_run(module=module, faults=faults("sync-deaf=5@0.3"))
    report = run.run(log_path=tmp_path / "can_log.csv")
    c = run.controller
    deaf_cycle = round(0.3 / c.period)
    if tpdo_timeout == 50:
        assert report.fault.node == 5 and report.fault.reason.startswith(
            "EMCY 0x8700 (sync controller: SYNC lost for longer than the drive's SYNC loss timeout)")
        # the alarm 20 ms (5 periods) after the last SYNC it heard (the cycle before it went deaf),
        # the EMCY read in the cycle that follows
        assert report.fault.cycle == deaf_cycle - 1 + 5
    else:
        assert report.fault.node == 5 and report.fault.reason == "stale TPDO: none for 3 cycles"
    assert [(d.motor.node_id, code) for _, d, code, _, _ in c.emcy_log] == [(5, 0x8700)]
    states = run.sim.states()
    assert states.pop(5) == "FAULT" and set(states.values()) == {"SWITCH ON DISABLED"}
    assert c.not_disabled == {}  # drive 5's FAULT read back by SDO
    assert_left_de_energised(run, nodes=[1, 2, 3, 4, 6])


def test_a_slow_boot_is_waited_for_and_reported(make_run):
    run = make_run(faults=faults("boot=3:0.3"))
    run.bring_up()
    boot = run.controller.boot_s
    assert sorted(boot) == list(range(1, 7))
    assert 0.3 <= boot[3] < 0.3 + 0.2 and max(t for n, t in boot.items() if n != 3) < 0.1


@pytest.mark.parametrize("boot_timeout, up", [(0.2, False), (0.6, True)])
def test_a_boot_beyond_the_timeout_is_named(make_run, boot_timeout, up):
    module = ActuationModule().validate()
    module.can.boot_timeout_s = boot_timeout
    run = make_run(module=module, faults=faults("boot=4:0.4"))
    if up:
        c = run.bring_up().controller
        assert c.phase is Phase.ENABLE and c.boot_s[4] >= 0.4
        return
    with pytest.raises(BringUpError, match=r"no boot-up from node 4 within 0.2 s \(\[can\] boot_timeout_s\)") as e:
        run.bring_up()
    assert e.value.node == 4
