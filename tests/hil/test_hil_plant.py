"""The closed loop through the physics: the controller, the simulated drives and the tail
itself on elastic cables (firmware_sim.TailPlant)."""


import numpy as np
import pytest

import usrt
from firmware_sim import MotorModel
from usrt.control import ActuationModule

from helpers import csv_rows
from hil_rig import faults, log_is_complete, solved_sweep


def commanded_displacements(module, sp):
    """The cable displacements the setpoints command, (samples, 3, n_segments)."""
    d = np.zeros((len(sp.t), 3, 2))
    for i, m in enumerate(module.motors):
        d[:, m.cable - 1, m.segment - 1] = (sp.position[:, i] - m.zero_counts) / m.counts_per_metre()
    return d


def streamed(run):
    """Plant samples over the stream, on the setpoints' time axis."""
    t = np.array(run.plant.t) - run.stream_reached()
    inside = (t >= -1e-9) & (t <= run.setpoints.t[-1] - run.setpoints.t[0] + 1e-9)
    return t[inside], np.array(run.plant.q)[inside], np.array(run.plant.T)[inside]


def test_stiff_cables_follow_the_dynamic_model(make_run, tail):
    """The dynamic model on the displacements actually commanded (slack margins and all)
    predicts what the stiff-cabled tail does behind the drives."""
    module = ActuationModule().validate()
    sp = solved_sweep(module)
    predicted = tail.simulate(usrt.Trajectory(sp.t, delta_des=commanded_displacements(module, sp)), sp.t)
    errors = {}
    for k in (2e4, 2e6):
        run = make_run(setpoints=sp, module=module, plant=dict(tail=tail, stiffness=k, damping=50 * np.sqrt(k / 2e4)))
        assert run.run().fault is None
        t, q, _ = streamed(run)
        q_pred = np.array([np.interp(t, sp.t - sp.t[0], predicted.q[:, i]) for i in range(tail.nq)]).T
        errors[k] = np.abs(q - q_pred).max()
    # stated bound: 5 mrad with 2e6 N/m cables (what remains is the drives' own following error)
    assert errors[2e6] < 5e-3
    assert errors[2e6] < 0.2 * errors[2e4]


def test_a_follower_paid_out_with_margin_carries_nothing(make_run, tail):
    module = ActuationModule().validate()
    sp = solved_sweep(module)
    run = make_run(setpoints=sp, module=module, plant=dict(tail=tail))
    assert run.run().fault is None
    t, _, T = streamed(run)
    # a slack cable has no torque feed-forward; its margin is fully paid out 0.05 s (the
    # ramp, 13 cycles) inside each slack run
    slack_samples = 0
    for i, m in enumerate(module.motors):
        slack = np.isclose(sp.torque[:, i], 0.0)
        for s in np.nonzero(slack)[0]:
            if slack[max(0, s - 13):s + 14].all():
                k = np.argmin(np.abs(t - (sp.t[s] - sp.t[0])))
                assert T[k, m.cable - 1, m.segment - 1] == 0.0, (m.name, sp.t[s])
                slack_samples += 1
    assert slack_samples > 200


def test_a_drive_fault_mid_sweep_brings_the_tail_to_rest(make_run, tail, tmp_path):
    module = ActuationModule().validate()
    sp = solved_sweep(module)
    probe = make_run(setpoints=sp, module=module, plant=dict(tail=tail))
    probe.run()
    mid = probe.stream_reached() + 0.25  # half-way through the sweep
    run = make_run(setpoints=sp, module=module, plant=dict(tail=tail), faults=faults(f"emcy=3@{mid}"))
    report = run.run(log_path=tmp_path / "can_log.csv", plant_path=tmp_path / "plant.csv", settle_s=1.5)
    c = run.controller
    assert report.fault.node == 3 and report.fault.reason.startswith("EMCY 0x2310")
    assert c.log.cycles[report.fault.cycle][2] == "stopping"
    assert log_is_complete(c)
    states = run.sim.states()
    assert states.pop(3) == "FAULT" and set(states.values()) == {"SWITCH ON DISABLED"}
    # the plant went on after the stop, the drives braked: its energy only falls, to rest
    t = np.array(run.plant.t)
    after = t > report.fault.t + 3 * c.period
    energy = run.plant.energy()[after]
    assert (np.diff(energy) <= 1e-6 * np.abs(energy).max()).all()
    assert energy[-1] < energy[0]
    assert np.abs(run.plant.v[-1]).max() < 0.05
    # both logs hold everything: every cycle, and the plant to the end of the settling
    rows = csv_rows(tmp_path / "plant.csv")
    assert len(rows) == len(t) and float(rows[-1]["t"]) == pytest.approx(t[-1])
    assert t[-1] == pytest.approx(c.cycle * c.period + 1.5, abs=c.period)


def hold_tip(make_run, tail, module, setpoints, bandwidth):
    run = make_run(setpoints=setpoints, module=module, plant=dict(tail=tail),
                   motor_model=MotorModel(bandwidth_hz=bandwidth, loop_rate_hz=max(2000.0, 20 * bandwidth)))
    assert run.run().fault is None
    t, q, _ = streamed(run)
    hold = t > t[-1] - 0.3  # the last 0.3 s of the hold, settled
    return np.array([tail.kinematics(x)["disks"][-1] for x in q[hold]])


def test_feed_forward_keeps_the_tip_where_ideal_drives_put_it(make_run, tail):
    """Bend to the sweep's start and hold: the tip against the tip that near-ideal drives
    (400 Hz loops) reach with the same commands. Without the tension feed-forward each
    loaded cable sags by tau / Kp and the tip moves."""
    module = ActuationModule().validate()
    sp = solved_sweep(module)
    hold = type(sp)(t=np.linspace(0, 1.0, 251), position=np.repeat(sp.position[:1], 251, axis=0),
                    velocity=np.zeros((251, 6)), torque=np.repeat(sp.torque[:1], 251, axis=0), motors=sp.motors)
    none = type(hold)(t=hold.t, position=hold.position, velocity=hold.velocity, torque=np.zeros_like(hold.torque),
                      motors=hold.motors)
    ideal = hold_tip(make_run, tail, module, hold, 400.0)
    with_ff = np.linalg.norm(hold_tip(make_run, tail, module, hold, 40.0) - ideal, axis=1).max()
    without = np.linalg.norm(hold_tip(make_run, tail, module, none, 40.0) - ideal, axis=1).max()
    assert without > 5e-5  # the sag is visible at the tip: tens of micrometres at 40 Hz
    assert with_ff < 0.2 * without


def test_the_closed_loop_is_deterministic(make_run, tail, tmp_path):
    module = ActuationModule().validate()
    sp = solved_sweep(module)
    logs = []
    for k in range(2):
        run = make_run(setpoints=sp, module=module, plant=dict(tail=tail))
        run.run(log_path=tmp_path / f"can{k}.csv", plant_path=tmp_path / f"plant{k}.csv")
        logs.append(((tmp_path / f"can{k}.csv").read_bytes(), (tmp_path / f"plant{k}.csv").read_bytes()))
    assert logs[0] == logs[1]


def test_with_friction_the_drives_feel_what_the_motors_pull(make_run, tmp_path):
    """mu_cable > 0: each cycle the plant's motor tensions are its tie-off tensions through
    the holes' capstan law (recomputed here from the holes and the cables' rates J(q) v),
    and those load the drives; plant.csv carries both."""
    from helpers import capstan_motor_tensions

    tail = usrt.Tail(usrt.Parameters(mu_cable=0.15))
    run = make_run(plant=dict(tail=tail))
    assert run.run(plant_path=tmp_path / "plant.csv").fault is None
    p = run.plant
    gains = []
    for q, v, T, Tm in zip(p.q, p.v, p.T, p.Tm):
        assert np.allclose(Tm, capstan_motor_tensions(tail, q, v, T), rtol=1e-12, atol=1e-12)
        gains.append(Tm[T > 0.5] / T[T > 0.5])
    gains = np.concatenate(gains)
    assert gains.max() > 1.02 and gains.min() < 0.98, "the move pulls in and pays out"
    for drive, k, j, _, _, arm in p.cables:
        assert drive.load.torque == arm * p.Tm[-1][j, k]
    rows = csv_rows(tmp_path / "plant.csv")
    assert float(rows[-1]["Tm2_1"]) == p.Tm[-1][1, 0] and float(rows[-1]["T2_1"]) == p.T[-1][1, 0]
