"""Every injected fault is detected: which drive, why, within how many cycles; all drives
end de-energised (SWITCH ON DISABLED, or FAULT), by their own state and by the last
controlwords on the bus; the log is complete up to the end, on disk too."""

import math

import pytest

from firmware_sim import ConstantLoad
from usrt.control import ActuationModule, Phase

from helpers import csv_rows
from hil_rig import STATE_AFTER_STOP, assert_left_de_energised, faults, log_is_complete, smooth_move


def run_with(make_run, tmp_path, *specs, seed=0, **kw):
    run = make_run(faults=faults(*specs, seed=seed), **kw)
    path = tmp_path / "can_log.csv"
    report = run.run(log_path=path)
    c = run.controller
    assert report.fault is c.fault is not None
    assert c.phase is Phase.STOPPED
    assert log_is_complete(c)
    cycles = sorted({int(row["cycle"]) for row in csv_rows(path)})
    assert cycles == list(range(c.cycle))  # the file holds every cycle, the fault's and after
    assert c.fault.cycle in cycles
    # the quick stop went out in the cycle the fault was found
    assert c.log.cycles[c.fault.cycle][9] == (0x02,) * 6
    assert c.log.cycles[-1][9] == (0x00,) * 6  # and Disable Voltage last
    assert_left_de_energised(run)
    return run, c.fault


def cycle_of(t, period):
    return math.ceil(t / period - 1e-9)


def test_silent_drive_is_a_stale_tpdo(make_run, tmp_path):
    run, fault = run_with(make_run, tmp_path, "silent=3@0.2")
    period = run.controller.period
    assert fault.node == 3 and fault.reason.startswith("stale TPDO")
    timeout = run.module.can.tpdo_timeout_cycles
    assert fault.cycle - cycle_of(0.2, period) <= timeout + 1
    # it still hears the master: stopped and disabled like the others, but it cannot say so
    assert set(run.sim.states().values()) == {"SWITCH ON DISABLED"}
    assert run.controller.not_disabled == {"m3": "OPERATION ENABLED"}


def test_lost_heartbeat_after_three_periods(make_run, tmp_path):
    run, fault = run_with(make_run, tmp_path, "silent-heartbeat=5@0.2")
    c = run.controller
    assert fault.node == 5 and fault.reason.startswith("heartbeat lost")
    last = c.drives[4].heartbeat_t
    limit = run.module.can.heartbeat_loss_periods * run.module.can.heartbeat_ms * 1e-3
    assert last <= 0.2 + 1e-9
    assert limit < fault.t - last <= limit + c.period + 1e-9
    assert set(run.sim.states().values()) == {"SWITCH ON DISABLED"}
    assert c.not_disabled == {}  # its TPDOs still say so


@pytest.mark.parametrize("kind, code", [("overcurrent", 0x2310), ("following-error", 0x8611)])
def test_emcy_is_caught_in_the_next_cycle(make_run, tmp_path, kind, code):
    run, fault = run_with(make_run, tmp_path, f"emcy=2@0.3:{kind}")
    assert fault.node == 2 and fault.reason.startswith(f"EMCY 0x{code:04X}")
    assert fault.cycle - cycle_of(0.3, run.controller.period) <= 1
    states = run.sim.states()
    assert states.pop(2) == "FAULT"
    assert set(states.values()) == {"SWITCH ON DISABLED"}


def test_dropped_frames_are_caught(make_run, tmp_path):
    run, fault = run_with(make_run, tmp_path, "drop=0.3@0.2", seed=7)
    assert fault.reason.startswith(("stale TPDO", "heartbeat lost"))
    assert all(s in STATE_AFTER_STOP for s in run.sim.states().values())


def test_dropped_frames_are_seeded(make_run, tmp_path):
    a = run_with(make_run, tmp_path, "drop=0.3@0.2", seed=7)[1]
    b = run_with(make_run, tmp_path, "drop=0.3@0.2", seed=7)[1]
    c = run_with(make_run, tmp_path, "drop=0.3@0.2", seed=8)[1]
    assert (a.node, a.cycle, a.reason) == (b.node, b.cycle, b.reason)
    assert (a.node, a.cycle) != (c.node, c.cycle)


def test_bus_send_error_stops_the_run(make_run, tmp_path):
    run, fault = run_with(make_run, tmp_path, "send-errors=0.3:2")
    assert fault.reason.startswith("bus send error") and fault.node == 1
    assert fault.cycle == cycle_of(0.3, run.controller.period)
    # the second failure hits the first quick stop; the next cycle's gets through
    assert set(run.sim.states().values()) == {"SWITCH ON DISABLED"}


def test_following_error_beyond_the_limit(make_run, tmp_path):
    module = ActuationModule().validate()
    # a cable load beyond what drive 5 may deliver (0.5 N m): it cannot hold its position
    loads = {n: ConstantLoad(0.8 if n == 5 else 0.0) for n in range(1, 7)}
    run, fault = run_with(make_run, tmp_path, module=module, setpoints=smooth_move(module), loads=loads)
    assert fault.node == 5 and fault.reason.startswith("following error")
    assert abs(int(fault.reason.split()[2])) > module.motors[4].following_error_limit
    assert all(s in STATE_AFTER_STOP for s in run.sim.states().values())


def run_breaking_at(run, cycle, breakage):
    """Lockstep, with ``breakage(sim)`` done to the module after ``cycle`` cycles."""
    run.bring_up()
    c, sim = run.controller, run.sim
    while c.step():
        sim.poll()
        sim.advance(c.period)
        if c.cycle == cycle:
            breakage(sim)
    return c


@pytest.mark.parametrize("tpdo_timeout", [3, 50])
def test_a_drive_leaving_nmt_operational_is_caught(make_run, tpdo_timeout):
    """The drive drops to NMT STOPPED on its own: no more PDOs (a stale TPDO after
    ``tpdo_timeout`` cycles), and its next heartbeat says so (one every 100 ms)."""
    module = ActuationModule().validate()
    module.can.tpdo_timeout_cycles = tpdo_timeout
    run = make_run(module=module)
    c = run_breaking_at(run, 100, lambda sim: sim.drives[6].node.nmt.send_command(0x02))
    assert c.fault.node == 6
    if tpdo_timeout == 3:
        assert c.fault.reason == "stale TPDO: none for 3 cycles" and c.fault.cycle == 100 + 3
    else:
        assert c.fault.reason == "left NMT OPERATIONAL (heartbeat reports STOPPED)"
        assert 0 < (c.fault.cycle - 100) * c.period <= run.module.can.heartbeat_ms * 1e-3 + c.period
    # in NMT STOPPED it takes neither PDO nor SDO: still enabled after the cycles, until the end of
    # the run brings it to PRE-OPERATIONAL and disables it by SDO
    assert run.sim.drives[6].sm.state == "OPERATION ENABLED" and run.sim.drives[6].energised
    run.finish()
    assert c.not_disabled == {} and c.drives[5].state_name == "SWITCH ON DISABLED"
    assert_left_de_energised(run)


def stopped_and_losing_answers(kept_every, lost):
    """A breakage: drive 6 leaves NMT OPERATIONAL on its own (no PDO reaches it any more)
    and its SDO server sends only every ``kept_every``-th answer (None: none), as on a
    loaded bus or with a broken transmitter; the lost answers go to ``lost``."""
    def breakage(sim):
        drive = sim.drives[6]
        drive.node.nmt.send_command(0x02)
        send, answers = drive.node.sdo.send_response, iter(range(10 ** 6))

        def send_response(response):
            if kept_every is None or next(answers) % kept_every != kept_every - 1:
                lost.append(response)
            else:
                send(response)
        drive.node.sdo.send_response = send_response
    return breakage


def test_a_drive_whose_sdo_answers_go_missing_is_still_secured(make_run):
    """Two answers of every three go missing: the end of the run asks again, up to
    [can] sdo_retries times a transfer, and the drive is disabled and says so."""
    module = ActuationModule().validate()
    module.can.sdo_retries = 2
    run, lost = make_run(module=module), []
    c = run_breaking_at(run, 100, stopped_and_losing_answers(3, lost))
    assert run.sim.drives[6].sm.state == "OPERATION ENABLED" and run.sim.drives[6].energised
    run.finish()
    assert lost
    assert run.sim.drives[6].sm.state == "SWITCH ON DISABLED" and not run.sim.drives[6].energised
    assert c.not_disabled == {} and c.drives[5].state_name == "SWITCH ON DISABLED"
    assert_left_de_energised(run)


def test_a_drive_that_hears_but_cannot_answer_is_stopped_blind(make_run):
    """No answer at all: its state is unknown, so it gets the quick stop, the stop's time
    and Disable Voltage all the same, and the run reports it as not confirmed."""
    run, lost = make_run(), []
    c = run_breaking_at(run, 100, stopped_and_losing_answers(None, lost))
    run.finish()
    assert lost
    assert run.sim.drives[6].sm.state == "SWITCH ON DISABLED" and not run.sim.drives[6].energised
    assert c.not_disabled == {"m6": "OPERATION ENABLED"}
    assert c.fault is not None and c.fault.node == 6


def test_a_statusword_matching_no_state_is_caught(make_run):
    def garble(sim):
        sim.drives[2].sm.statusword = lambda: 0x0001  # no CiA 402 state has it
        sim.drives[2]._compile_layout()

    run = make_run()
    c = run_breaking_at(run, 100, garble)
    assert c.fault.node == 2 and c.fault.reason == "statusword 0x0001 matches no CiA 402 state"
    assert c.fault.cycle - 100 <= 2
