"""The tail on a floating body in flight (docs/model.md section 8): the total linear momentum
changes by gravity alone, the angular momentum about the system's centre of mass is
conserved, a very heavy body is a base in free fall, and a tail's swing turns the body as
the angular-momentum balance says. Momenta from the outputs and the kinematics alone."""

import numpy as np
import pytest

import usrt
from helpers import assert_cables_hold, sweep_q
from momentum import system

BENT = np.r_[np.full(6, 0.25), np.full(6, -0.1)]
TIGHT = usrt.SimulationOptions(rtol=1e-10, atol=1e-12)
G = np.array([-9.81, 0.0, 0.0])


def robot(scale=1.0):
    """A small legged robot's body, 4 kg: a 0.40 x 0.20 x 0.12 m box along the tail's axis, its
    centre of mass 0.25 m ahead of the tail's base (scale multiplies mass and inertia)."""
    m = 4.0
    inertia = m / 12 * np.array([0.20 ** 2 + 0.40 ** 2, 0.12 ** 2 + 0.40 ** 2, 0.12 ** 2 + 0.20 ** 2])
    return usrt.Body(scale * m, scale * inertia, com=[0.01, 0.0, -0.25])


def test_momentum_is_conserved_but_for_gravity(tail):
    body = robot()
    start = usrt.BodyState(rpy=(0.5, -0.2, 0.3), velocity=[1.0, 0.5, -2.0], angular_velocity=[0.3, -0.8, 2.0])
    t = np.linspace(0.0, 0.5, 51)
    res = tail.simulate_passive(BENT, np.zeros(12), 0.5, t, options=TIGHT, body=body, body_state=start)
    totals = [system(tail, body, *row) for row in zip(res.q, res.v, res.body_orientation, res.body_velocity,
                                                        res.body_angular_velocity)]
    M = totals[0][0]
    P = np.array([x[2] for x in totals])
    H = np.array([x[3] for x in totals])
    np.testing.assert_allclose(P, P[0] + M * t[:, None] * G, rtol=0, atol=1e-7 * M * 9.81 * t[-1])
    assert np.abs(H - H[0]).max() < 1e-7 * np.abs(H[0]).max()
    # the centre of mass falls on its parabola, the body itself does not
    com = np.array([x[1] for x in totals]) + res.body_position
    np.testing.assert_allclose(com, com[0] + P[0] / M * t[:, None] + 0.5 * G * t[:, None] ** 2, atol=1e-8)
    assert np.abs(res.q - BENT).max() > 0.05 and np.abs(res.body_angular_velocity - start.angular_velocity).max() > 0.1
    np.testing.assert_allclose(np.linalg.norm(res.body_orientation, axis=1), 1.0, atol=1e-15)


def test_momentum_through_the_cables_switches(tail):
    """A swing driven by the cables, switching taut sets (impacts included): the cables act
    inside the system, so its momenta are those of a free body still."""
    body = robot()
    T = 0.3
    t = np.linspace(0.0, T, 301)
    s = t / T
    psi = np.radians(60) * s ** 3 * (10 - 15 * s + 6 * s ** 2)
    q_des = np.c_[np.tile(np.radians(25) * np.cos(psi)[:, None], 6), np.tile(-np.radians(25) * np.sin(psi)[:, None], 6)]
    res = tail.simulate(usrt.Trajectory(t, q_des=q_des), t[::10], body=body,
                        body_state=usrt.BodyState(rpy=(np.radians(30), 0, 0)),
                        options=usrt.SimulationOptions(rtol=1e-8, atol=1e-10))
    assert res.stats["events"] >= 3
    totals = [system(tail, body, *row) for row in zip(res.q, res.v, res.body_orientation, res.body_velocity,
                                                        res.body_angular_velocity)]
    M = totals[0][0]
    P = np.array([x[2] for x in totals])
    H = np.array([x[3] for x in totals])
    np.testing.assert_allclose(P, M * t[::10, None] * G, rtol=0, atol=1e-7)
    assert np.abs(H).max() < 1e-8                          # kg m^2/s: from rest, none
    assert np.abs(res.body_angular_velocity).max() > 0.5  # while the body did turn


def test_a_heavy_body_is_a_base_in_free_fall():
    """The heavier the body, the nearer the tail's motion to that on a fixed base without
    gravity (the frame falling with it), by the body's mass ratio."""
    tail = usrt.Tail()
    t = np.linspace(0.0, 0.3, 31)
    free_fall = usrt.Tail(usrt.Parameters(g=0.0)).simulate_passive(BENT, np.zeros(12), 0.3, t, options=TIGHT)
    gaps = []
    for scale in (1.0, 100.0, 10000.0):
        res = tail.simulate_passive(BENT, np.zeros(12), 0.3, t, options=TIGHT, body=robot(scale))
        gaps.append(np.abs(res.q - free_fall.q).max())
    assert gaps[0] > 1e-3                   # a 4 kg body moves under the tail
    assert gaps[1] < gaps[0] / 30 and gaps[2] < gaps[1] / 30
    assert gaps[2] < 1e-4


def test_a_swing_turns_the_body_as_the_angular_momentum_balance_says(tail):
    """From rest the angular momentum about the centre of mass stays zero: at each output the
    body's angular velocity is the one that cancels the tail's, H(Omega) = 0 (linear in
    Omega, solved here), and its orientation that rate integrated (by the midpoint rule)."""
    body = robot()
    t = np.linspace(0.0, 0.4, 401)
    res = tail.simulate_passive(BENT, np.zeros(12), 0.4, t, options=TIGHT, body=body)

    def balancing_rate(q, v):
        H0 = system(tail, body, q, v, [1, 0, 0, 0], np.zeros(3), np.zeros(3))[3]
        A = np.column_stack([system(tail, body, q, v, [1, 0, 0, 0], np.zeros(3), e)[3] - H0 for e in np.eye(3)])
        return np.linalg.solve(A, -H0)

    predicted = np.array([balancing_rate(q, v) for q, v in zip(res.q, res.v)])
    np.testing.assert_allclose(res.body_angular_velocity, predicted, rtol=0, atol=1e-7)
    # the orientation: q' = q (x) (0, Omega) / 2, stepped with the rates at each output
    quat = np.array([1.0, 0, 0, 0])
    for k in range(len(t) - 1):
        w = 0.5 * (predicted[k] + predicted[k + 1]) * (t[k + 1] - t[k])
        angle = np.linalg.norm(w)
        step = np.r_[np.cos(angle / 2), np.sin(angle / 2) * w / angle] if angle > 0 else np.array([1.0, 0, 0, 0])
        a, b = quat, step
        quat = np.r_[a[0] * b[0] - a[1:] @ b[1:], a[0] * b[1:] + b[0] * a[1:] + np.cross(a[1:], b[1:])]
    turned = 2 * np.degrees(np.arccos(min(1.0, abs(res.body_orientation[-1][0]))))
    error = 2 * np.degrees(np.arccos(min(1.0, abs(quat @ res.body_orientation[-1]))))
    assert turned > 5.0          # degrees: the swing turns the body
    assert error < 1e-3 * turned


def test_bad_bodies_are_refused(tail):
    with pytest.raises(ValueError, match="Body.mass"):
        usrt.Body(0.0, [1, 1, 1])
    with pytest.raises(ValueError, match="triangle inequality"):
        usrt.Body(1.0, [0.01, 0.01, 0.05])
    with pytest.raises(ValueError, match=r"inertia: expected shape \(3, 3\)"):
        usrt.Body(1.0, np.eye(2))
    with pytest.raises(ValueError, match="body_state: only with body"):
        tail.simulate_passive(BENT, np.zeros(12), 0.1, body_state=usrt.BodyState())
    with pytest.raises(ValueError, match="not both"):
        tail.simulate_passive(BENT, np.zeros(12), 0.1, body=robot(), base=usrt.BaseMotion.still())
    with pytest.raises(ValueError, match="not a unit quaternion"):
        usrt.BodyState(orientation=[1.0, 0.1, 0, 0])


def test_the_reference_sweep_on_a_body_released_rolled(tail):
    """Released rolled 0.3 rad, the tail's load changes at once: within 13 ms segment 1
    releases its cables (all of them once) and takes them up again (impacts), one switch
    after another; every switch is judged after its impact, so the run goes on to the end
    with every cable pulling or paid out."""
    t, q = sweep_q()
    res = tail.simulate(usrt.Trajectory(t, q_des=q), t, body=robot(), body_state=usrt.BodyState(rpy=(0.3, 0, 0)))
    assert res.t[-1] == t[-1]
    early = [(e["reason"], e["to"]) for e in res.events if e["t"] < 0.013 and e["segment"] == 1]
    assert len(early) >= 4 and ("tension", ()) in early and ("stretch", (1,)) in early
    assert_cables_hold(tail, q, res)
