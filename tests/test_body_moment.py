"""Body-moment tracking: a target built from a known motion's own body moment (from its
momentum, written out in the test from the kinematics) is planned back within a few per
cent, and tracked through the plant -- the drives and the tail on elastic cables -- within
what the model predicts plus the drives' lag."""

import numpy as np
import pytest

import usrt
from usrt.control import ActuationModule
from usrt.control.body_moment import (body_moment, body_moment_setpoints, plan_body_moment, read_body_moment,
                                      rms_norm, segment_angles_to_q, tracking_error)
from usrt.control.streaming import StreamRun
from usrt.errors import InputError

from momentum import tail_momentum

SECONDS = 1.2
STIFFNESS, DAMPING = 2.0e4, 50.0
G = np.array([-9.81, 0.0, 0.0])


@pytest.fixture(scope="module")
def tail():
    return usrt.Tail(usrt.Parameters())


def known_motion(tail, t):
    """Each segment, bent in theta (never straight: the taut sets hold), swung out and back
    (1 - cos) by its own phi and theta amplitudes: (q, v) in closed form."""
    bias = np.radians([0.0, 0.0, 8.0, 8.0])       # phi_1, phi_2, theta_1, theta_2
    amplitude = np.radians([8.0, -5.0, -4.0, 5.0])
    w = 2 * np.pi / SECONDS
    b, b_dot = 0.5 * (1 - np.cos(w * t)), 0.5 * w * np.sin(w * t)
    return segment_angles_to_q(tail, bias + b[:, None] * amplitude), \
        segment_angles_to_q(tail, b_dot[:, None] * amplitude)


def moment_from_momentum(tail, t, q, v):
    """M_b = sum c_j x m_j g - dH_o/dt (docs/model.md section 8), H_o from the kinematics,
    its rate by central differences in time."""
    m = tail.params.mass
    H = np.array([tail_momentum(tail, x, y)[1] for x, y in zip(q, v)])
    weight = np.array([np.cross(tail.kinematics(x)["coms"], m[:, None] * G).sum(axis=0) for x in q])
    return weight - np.gradient(H, t, axis=0)


@pytest.fixture(scope="module")
def target(tail):
    t = np.arange(0.0, SECONDS + 1e-9, 0.004)
    q, v = known_motion(tail, t)
    return t, moment_from_momentum(tail, t, q, v), q


def test_the_body_moment_is_the_engines_of_the_motion(tail, target):
    t, M, q = target
    inner = slice(2, -2)  # the ends' one-sided differences
    np.testing.assert_allclose(body_moment(tail, t, q)[inner], M[inner], atol=2e-3 * np.abs(M).max())


def test_a_feasible_target_is_planned_back(tail, target):
    t, M, _ = target
    plan = plan_body_moment(tail, t, M, knot_s=0.1)
    straight = tail.body_wrench(np.zeros(tail.nq))[3:]
    assert rms_norm(M - straight) > 0.15 * rms_norm(M)  # the motion moves the moment, not only the weight does
    assert plan.converged and plan.relative_error < 0.02, plan.status
    # against what the bend adds to the straight tail's weight, too
    assert plan.rms_error < 0.05 * rms_norm(M - straight)
    # the plan's moment is the engine's of the plan's motion
    np.testing.assert_allclose(plan.moment, tail.body_wrench(plan.q, plan.v, plan.a)[:, 3:], atol=1e-12)
    assert np.abs(plan.q).max() <= tail.params.beta_lim


def test_an_infeasible_target_is_reported_not_planned(tail, target):
    t, M, _ = target
    plan = plan_body_moment(tail, t, 20 * M, knot_s=0.1)  # twenty times: the stops end it
    assert plan.relative_error > 0.3
    assert np.abs(plan.q).max() <= tail.params.beta_lim + 1e-12


def test_the_target_is_tracked_through_the_plant(tail, target):
    t, M, _ = target
    module = ActuationModule().validate()
    tracking = body_moment_setpoints(tail, module, t, M, STIFFNESS, DAMPING, knot_s=0.1)
    assert tracking.model_error < 0.12
    run = StreamRun(module, tracking.setpoints, {"interface": "virtual", "channel": "usrt-test-body-moment"},
                    sim=True, plant=dict(tail=tail, stiffness=STIFFNESS, damping=DAMPING))
    try:
        report = run.run()
        pt, pq, pv = np.array(run.plant.t), np.array(run.plant.q), np.array(run.plant.v)
        reached = run.stream_reached()
    finally:
        run.close()
    assert report.fault is None, report.fault
    achieved = tail.body_wrench(pq, pv, np.gradient(pv, pt, axis=0))[:, 3:]
    _, relative = tracking_error(t, M, pt - reached + t[0], achieved)
    # the drives add their lag to the model's: a CSP drive is a cycle behind its target and
    # its position loop (its bandwidth f) about 1 / (2 pi f) behind that
    period = 1.0 / module.can.rate_hz
    lag = period + 1.0 / (2 * np.pi * firmware_bandwidth())
    late = np.stack([np.interp(t - lag, t, M[:, i]) for i in range(3)], axis=1)
    lag_error = rms_norm((late - M)[t >= lag]) / rms_norm(M)
    assert relative <= tracking.model_error + lag_error, (relative, tracking.model_error, lag_error)


def firmware_bandwidth():
    from usrt.control.motor_model import MotorModel
    return MotorModel().bandwidth_hz


def test_a_target_file_is_read_and_its_faults_named(tmp_path):
    path = tmp_path / "target.csv"
    path.write_text("t,Mb_x,Mb_y,Mb_z\n0,0,1,0\n0.1,0,1.1,0\n0.2,0,1.2,0\n0.3,0,1.1,0\n")
    t, M = read_body_moment(path)
    assert t.tolist() == [0, 0.1, 0.2, 0.3] and M[:, 1].tolist() == [1, 1.1, 1.2, 1.1]
    path.write_text("t,Mb_x,Mb_y\n0,0,1\n")
    with pytest.raises(InputError, match="no column Mb_z"):
        read_body_moment(path)
    path.write_text("t,Mb_x,Mb_y,Mb_z\n0,0,1,0\n0.1,0,,0\n0.2,0,1.2,0\n0.3,0,1.1,0\n")
    with pytest.raises(InputError, match="row 2: Mb is empty"):
        read_body_moment(path)
    path.write_text("t,Mb_x,Mb_y,Mb_z\n0,0,1,0\n0.2,0,1,0\n0.1,0,1.2,0\n0.3,0,1.1,0\n")
    with pytest.raises(InputError, match="row 3: t = 0.1 does not increase"):
        read_body_moment(path)
