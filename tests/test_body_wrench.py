"""The body wrench (docs/model.md section 8): the tail's force and moment on the body,
against its weight in statics, against the rate of its momentum in dynamics (from the
kinematics alone, differentiated in time), on a fixed and on a moving base; and its
independence of the cables and springs."""

import numpy as np
import pytest

import usrt
from momentum import tail_momentum, world_motion

BENT = np.r_[np.full(6, 0.25), np.full(6, -0.1)]
TIGHT = usrt.SimulationOptions(rtol=1e-10, atol=1e-12)


def rate_of(x, dt):
    """d/dt of samples x (rows), fourth order: (-x[k+2] + 8 x[k+1] - 8 x[k-1] + x[k-2]) / 12 dt,
    for rows 2..-3."""
    return (-x[4:] + 8 * x[3:-1] - 8 * x[1:-3] + x[:-4]) / (12 * dt)


def weight_and_moment(tail, q, g_b):
    coms = tail.kinematics(q)["coms"]
    m = tail.params.mass
    return np.r_[m.sum() * g_b, sum(np.cross(c, mj * g_b) for c, mj in zip(coms, m))]


def test_statics_is_the_weight_and_its_moment(tail, rng):
    for tilt in (None, usrt.BaseMotion.still(rpy=(0.4, -0.3, 0.2))):
        g_b = np.array([-9.81, 0, 0]) if tilt is None else tilt.at(0.0).rotation.T @ [-9.81, 0, 0]
        q = rng.uniform(-0.3, 0.3, 12)
        r = tail.solve_static(tail.cable_displacements(q), base=tilt)
        assert r.converged
        np.testing.assert_allclose(r.body_wrench, weight_and_moment(tail, r.q, g_b), rtol=0, atol=1e-13)
        np.testing.assert_allclose(tail.body_wrench(r.q, base=None if tilt is None else tilt.at(0.0)),
                                   r.body_wrench, rtol=0, atol=1e-15)
        seq = np.stack([tail.cable_displacements(q * s) for s in (0.5, 1.0)])
        sweep = tail.static_trajectory(seq, base=tilt)
        for s in range(2):
            np.testing.assert_allclose(sweep.body_wrench[s], weight_and_moment(tail, sweep.q[s], g_b), atol=1e-13)
    # an unconverged solve has no wrench
    tail.static_options = usrt.StaticOptions(max_iterations=1)
    r = tail.solve_static(tail.cable_displacements(np.full(12, 0.3)))
    assert not r.converged and np.isnan(r.body_wrench).all()


def test_dynamics_is_the_weight_less_the_rate_of_momentum(tail):
    """A passive release: F_b = M g - dP/dt, M_b = sum c x m g - dH_o/dt, with P and H_o
    from positions and rotations, their rates by central differences in time (from 10 ms
    on: the release's first transient is faster than 0.1 ms differences follow)."""
    dt = 1e-4
    t = np.arange(0.0, 0.2 + dt / 2, dt)
    res = tail.simulate_passive(BENT, np.zeros(12), t[-1], t, options=TIGHT)
    momenta = np.array([np.r_[tail_momentum(tail, q, v)] for q, v in zip(res.q, res.v)])
    rate = rate_of(momenta, dt)
    g = np.array([-9.81, 0, 0])
    expected = np.array([weight_and_moment(tail, q, g) for q in res.q[2:-2]]) - rate
    scale = np.abs(rate).max(axis=0)
    assert (scale > 0.1).all()                                # the dynamic part is large
    later = t[2:-2] > 0.01
    err = np.abs(res.body_wrench[2:-2] - expected)[later].max(axis=0)
    assert (err < 1e-6 * np.maximum(scale, 1.0)).all(), err
    # the outputs' wrench is the tail's at the outputs' (q, v, v')
    np.testing.assert_allclose(res.body_wrench, tail.body_wrench(res.q, res.v, res.vdot), rtol=0, atol=1e-12)


def test_on_a_moving_base_it_is_the_weight_less_the_rate_of_world_momentum(tail):
    """The same in the world: F_b = R_b^T (M g - dP/dt) with P the links' absolute momentum,
    M_b = R_b^T (sum (x - p_b) x m g - dH_p/dt - p_b' x P) about the moving o_1. The base's
    spline has its jerk jump at each sample, so the differences are taken where their
    stencil lies between two."""
    t_base = np.linspace(0.0, 0.3, 301)
    base = usrt.BaseMotion(t_base, position=np.c_[0.02 * np.sin(20 * t_base), 0.01 * t_base ** 2, -0.03 * t_base],
                           rpy=np.c_[0.3 * np.sin(15 * t_base), 0.2 * t_base, 0.1 * np.cos(10 * t_base)])
    dt = 1e-4
    t = np.arange(0.0, 0.2 + dt / 2, dt)
    res = tail.simulate_passive(BENT, np.zeros(12), t[-1], t, options=TIGHT, base=base)
    m = tail.params.mass
    g = np.array([-9.81, 0, 0])
    P, H, lever = [], [], []
    for k, (q, v) in enumerate(zip(res.q, res.v)):
        pose = base.at(t[k])
        x, x_dot, omega, I = world_motion(tail, q, v, pose.rotation, pose.position, pose.velocity,
                                          pose.angular_velocity)
        P.append((m[:, None] * x_dot).sum(axis=0))
        H.append(sum(np.cross(xj - pose.position, mj * vj) + Ij @ wj for xj, vj, mj, Ij, wj in zip(x, x_dot, m, I, omega)))
        lever.append(sum(np.cross(xj - pose.position, mj * g) for xj, mj in zip(x, m)))
    P_rate, H_rate = rate_of(np.array(P), dt), rate_of(np.array(H), dt)
    expected = []
    for k in range(2, len(t) - 2):
        pose = base.at(t[k])
        R = pose.rotation
        expected.append(np.r_[R.T @ (m.sum() * g - P_rate[k - 2]),
                              R.T @ (lever[k] - H_rate[k - 2] - np.cross(pose.velocity, P[k]))])
    expected = np.array(expected)
    centre = t[2:-2]
    to_knot = np.abs(centre - t_base[np.searchsorted(t_base, centre).clip(0, len(t_base) - 1)])
    to_knot = np.minimum(to_knot, np.abs(centre - t_base[(np.searchsorted(t_base, centre) - 1).clip(0)]))
    smooth = (centre > 0.01) & (to_knot > 2.5 * dt)
    assert smooth.sum() > 0.4 * len(centre)
    err = np.abs(res.body_wrench[2:-2] - expected)[smooth].max(axis=0)
    assert (err < 1e-6 * np.maximum(np.abs(expected).max(axis=0), 1.0)).all(), err
    # the base's motion is in it: the weight alone is far off
    still = np.array([weight_and_moment(tail, q, base.at(tk).rotation.T @ g) for q, tk in zip(res.q, t)])
    assert np.abs(res.body_wrench - still).max() > 1.0
    np.testing.assert_allclose(res.body_orientation[100], base.at(t[100]).orientation, atol=1e-15)


def test_independent_of_cables_and_springs(rng):
    """For a given motion the wrench does not depend on the tensions, springs, damping or
    stops (they act between the tail and the body): tails that differ in all of them agree."""
    stiff = usrt.Tail(usrt.Parameters(k_ex=[900.0, 800, 700, 600, 500, 400], k_cp=[5.0] * 6, c_dmp=[0.7] * 6,
                                      k0=500.0))
    plain = usrt.Tail(usrt.Parameters(k_ex=[0.0] * 6, k_cp=[0.1] * 6, c_dmp=[0.0] * 6))
    q, v, vdot = rng.uniform(-0.7, 0.7, (20, 12)), rng.uniform(-4, 4, (20, 12)), rng.uniform(-90, 90, (20, 12))
    np.testing.assert_array_equal(stiff.body_wrench(q, v, vdot), plain.body_wrench(q, v, vdot))
    # a dynamic run with taut cables: the outputs' wrench is the kinematic one, whatever T is
    t = np.linspace(0.0, 0.25, 126)
    q_des = np.zeros((126, 12))
    q_des[:, 6:] = np.radians(15) * np.cos(np.pi * t / 0.25)[:, None]
    res = stiff.simulate(usrt.Trajectory(t, q_des=q_des), t)
    assert np.abs(res.T).max() > 1.0
    np.testing.assert_allclose(res.body_wrench, plain.body_wrench(res.q, res.v, res.vdot), rtol=0, atol=1e-12)


def test_a_batch_and_a_base_motion(tail, rng):
    q, v, vdot = rng.uniform(-0.5, 0.5, (4, 12)), rng.uniform(-3, 3, (4, 12)), rng.uniform(-30, 30, (4, 12))
    t = np.linspace(0, 1, 11)
    base = usrt.BaseMotion(t, rpy=np.c_[0.5 * t, 0 * t, 0 * t], position=np.c_[t ** 2, 0 * t, 0 * t])
    when = np.array([0.1, 0.35, 0.5, 0.9])
    batch = tail.body_wrench(q, v, vdot, base=base, t=when)
    assert batch.shape == (4, 6)
    for s in range(4):
        np.testing.assert_array_equal(batch[s], tail.body_wrench(q[s], v[s], vdot[s], base=base.at(when[s])))
    with pytest.raises(ValueError, match="t: the time"):
        tail.body_wrench(q[0], base=base)
    with pytest.raises(ValueError, match="outside"):
        tail.body_wrench(q, base=base, t=np.array([0.1, 0.2, 0.3, 1.5]))
    with pytest.raises(ValueError, match="t: only with a BaseMotion"):
        tail.body_wrench(q[0], t=0.5)
    with pytest.raises(TypeError, match="base: expected"):
        tail.body_wrench(q[0], base="level")
