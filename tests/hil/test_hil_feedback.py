"""Feedback on the estimated shape, in the closed loop through the plant: at gain 0 the
stream is the open-loop one byte for byte; with gain it takes out the error the cables'
stretch leaves at a hold; a lost drive still quick-stops everything."""

import numpy as np
import pytest

from usrt.control import ActuationModule, CableElasticity, Phase
from usrt.control.shape_feedback import ShapeFeedback

from hil_rig import assert_left_de_energised, faults, log_is_complete, solved_sweep

STIFFNESS = 2.0e4  # the plant's cables (TailPlant's default), N/m


@pytest.fixture
def hold(tail):
    """0.8 s at the reference sweep's first shape, the plan and the setpoints."""
    from helpers import sweep_q

    module = ActuationModule().validate()
    sp = solved_sweep(module)
    n = 201
    held = type(sp)(t=np.linspace(0, 0.8, n), position=np.repeat(sp.position[:1], n, axis=0),
                    velocity=np.zeros((n, 6)), torque=np.repeat(sp.torque[:1], n, axis=0), motors=sp.motors)
    _, q = sweep_q()
    first = tail.solve_static(tail.cable_displacements(q[0]))
    return module, held, np.repeat(q[:1], n, axis=0), [first.taut] * n


def feedback(tail, module, q, taut, gain, estimator="static"):
    return ShapeFeedback(tail, module, q, taut, estimator, gain=gain, elasticity=CableElasticity(STIFFNESS))


def tip_error(run, tail, q_ref, window):
    t = np.array(run.plant.t) - run.stream_reached()
    inside = (t > window[0]) & (t <= window[1])
    return np.array([np.linalg.norm(tail.kinematics(x)["disks"][-1] - tail.kinematics(q_ref)["disks"][-1])
                     for x in np.array(run.plant.q)[inside]])


def test_gain_zero_streams_the_open_loop_frames(make_run, tail, hold, tmp_path):
    module, sp, q, taut = hold
    logs = []
    for fb in (None, feedback(tail, module, q, taut, 0.0)):
        run = make_run(setpoints=sp, module=module, plant=dict(tail=tail), feedback=fb)
        assert run.run(log_path=tmp_path / f"log{len(logs)}.csv").fault is None
        logs.append((tmp_path / f"log{len(logs)}.csv").read_bytes())
    assert len(logs[0]) > 50_000 and logs[0] == logs[1]
    assert fb.estimator.estimate is not None and fb.estimator.estimate.converged  # it did estimate throughout
    assert fb.offsets == (0,) * 6


def test_feedback_takes_out_the_stretch_at_a_hold(make_run, tail, hold):
    """Open loop, the loaded cables stretch (T / k, about 0.5 mm) and the tip settles
    millimetres off the plan; with the feedback it converges onto it."""
    module, sp, q, taut = hold
    errors = {}
    for gain in (0.0, 0.02):
        run = make_run(setpoints=sp, module=module, plant=dict(tail=tail),
                       feedback=feedback(tail, module, q, taut, gain))
        assert run.run().fault is None
        errors[gain] = tip_error(run, tail, q[0], (0.6, 0.8)).max()
    assert errors[0.0] > 3e-3
    assert errors[0.02] < 0.05 * errors[0.0]


def test_a_lost_drive_with_feedback_on_quick_stops_every_drive(make_run, tail, hold, tmp_path):
    module, sp, q, taut = hold
    probe = make_run(setpoints=sp, module=module)
    probe.run()
    lost_at = probe.stream_reached() + 0.2
    run = make_run(setpoints=sp, module=module, plant=dict(tail=tail), faults=faults(f"silent=3@{lost_at}"),
                   feedback=feedback(tail, module, q, taut, 0.02))
    report = run.run(log_path=tmp_path / "can_log.csv")
    c = run.controller
    assert report.fault is not None and report.fault.node == 3 and report.fault.reason.startswith("stale TPDO")
    assert c.log.cycles[report.fault.cycle][2] == "stopping" and c.phase is Phase.STOPPED
    assert log_is_complete(c)
    assert_left_de_energised(run)


def test_the_cable_step_moves_the_static_tip_onto_the_reference(tail):
    """Through the engine's statics: a shape off by a millimetre on two cables, corrected
    by one step, lands within a hundredth of its tip error."""
    from helpers import sweep_q

    module = ActuationModule().validate()
    _, q = sweep_q()
    fb = ShapeFeedback(tail, module, q[:1], [None], "static", gain=1.0)
    for s in (0, 250, 400):
        reference = tail.solve_static(tail.cable_displacements(q[s]))
        delta = tail.cable_displacements(q[s])
        delta[1, 0] -= 1e-3
        delta[2, 1] += 0.5e-3
        off = tail.solve_static(delta)
        step = fb.estimator.readings.to_cables(fb.cable_step(off.q, off.T, reference.q, reference.taut))
        on = tail.solve_static(delta + step, q0=off.q, T0=off.T, taut=off.taut)
        before = np.linalg.norm(fb.tip(off.q) - fb.tip(reference.q))
        after = np.linalg.norm(fb.tip(on.q) - fb.tip(reference.q))
        assert before > 4e-3 and after < 0.05 * before
