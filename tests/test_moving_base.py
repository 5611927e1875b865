"""The tail on a base moving as prescribed (docs/model.md section 8): physics the base's
motion must obey -- Galilean invariance, a constant acceleration as a change of gravity,
the spin of a straight tail about its axis, the relative equilibrium of a tail on a base
spinning about the vertical and about the tail's axis, the energy balance in the base frame -- and the joint rows
against a Newton-Euler pass written here, in the world, for a base on six joints."""

import numpy as np
import pytest
from scipy.optimize import root

import usrt
from momentum import inertias, link_motion

BENT = np.r_[np.full(6, 0.2), np.full(6, -0.1)]
TIGHT = usrt.SimulationOptions(rtol=1e-10, atol=1e-12)


def rot(axis, a):
    c, s = np.cos(a), np.sin(a)
    return {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def test_uniform_translation_changes_nothing(tail):
    t = np.linspace(0.0, 0.5, 11)
    base = usrt.BaseMotion(t, position=np.c_[3.0 * t, -1.0 * t, 2.0 * t + 5.0])
    assert base.is_still
    t_out = np.linspace(0.0, 0.5, 51)
    moving = tail.simulate_passive(BENT, np.zeros(12), 0.5, t_out, options=TIGHT, base=base)
    fixed = tail.simulate_passive(BENT, np.zeros(12), 0.5, t_out, options=TIGHT)
    assert np.abs(moving.q - fixed.q).max() < 1e-9
    assert np.abs(moving.body_wrench - fixed.body_wrench).max() < 1e-6
    np.testing.assert_allclose(moving.body_velocity, np.tile([3.0, -1.0, 2.0], (51, 1)), atol=1e-12)
    assert np.abs(fixed.q - BENT).max() > 0.05   # it swung


def test_a_constant_acceleration_is_a_change_of_gravity():
    """A base accelerating at a (base axes, not turning) makes the tail move as a still base
    under g - a would: another g and, for its direction, a tilt of the still base."""
    a = np.array([3.0, -4.0, 2.5])
    g_eff = np.array([-9.81, 0.0, 0.0]) - a
    down = g_eff / np.linalg.norm(g_eff)
    # the still base's orientation R with R^T (-e_x) = down: the rotation taking -e_x to it
    axis = np.cross([-1.0, 0.0, 0.0], down)
    angle = np.arccos(-down[0])
    axis /= np.linalg.norm(axis)
    tilt = usrt.BaseMotion.still(orientation=np.r_[np.cos(angle / 2), -np.sin(angle / 2) * axis])
    assert np.allclose(tilt.at(0.0).rotation.T @ [-1.0, 0, 0], down)
    t = np.linspace(0.0, 0.4, 21)
    accelerating = usrt.BaseMotion(t, position=0.5 * t[:, None] ** 2 * a[None, :])
    t_out = np.linspace(0.0, 0.4, 41)
    params = usrt.Parameters()
    moved = usrt.Tail(params).simulate_passive(BENT, np.zeros(12), 0.4, t_out, options=TIGHT, base=accelerating)
    params.g = float(np.linalg.norm(g_eff))
    heavier = usrt.Tail(params).simulate_passive(BENT, np.zeros(12), 0.4, t_out, options=TIGHT, base=tilt)
    assert np.abs(moved.q - heavier.q).max() < 1e-8
    assert np.abs(moved.body_wrench - heavier.body_wrench).max() < 1e-6
    level = usrt.Tail().simulate_passive(BENT, np.zeros(12), 0.4, t_out, options=TIGHT)
    assert np.abs(moved.q - level.q).max() > 0.01     # and it differs from the still, level base


def test_a_straight_tail_spinning_about_its_axis():
    """No gravity, springs that hold the straight shape: a base rolling about the tail's axis
    turns the tail with it (universal joints carry roll), straight; the body feels the links'
    axial inertia alone, M_z = -sum I_zz Omega_z', and no force."""
    params = usrt.Parameters(g=0.0, k_ex=[0.0] * 6)
    tail = usrt.Tail(params)
    t = np.linspace(0.0, 1.0, 501)
    roll = 0.8 * np.sin(2 * np.pi * t) + 3.0 * t
    base = usrt.BaseMotion(t, rpy=np.c_[roll, 0 * t, 0 * t])
    t_out = np.linspace(0.0, 1.0, 101)
    res = tail.simulate_passive(np.zeros(12), np.zeros(12), 1.0, t_out, options=TIGHT, base=base)
    assert np.abs(res.q).max() < 1e-12
    spin = np.array([base.at(x).angular_acceleration for x in t_out])
    assert np.abs(spin[:, :2]).max() < 1e-9 and np.abs(spin[:, 2]).max() > 10.0
    I_zz = sum(I[2] for I in params.inertia)
    np.testing.assert_allclose(res.body_wrench[:, 5], -I_zz * spin[:, 2], rtol=0, atol=1e-12)
    assert np.abs(res.body_wrench[:, :5]).max() < 1e-12
    np.testing.assert_allclose(res.body_angular_velocity[:, 2], 3.0 + 1.6 * np.pi * np.cos(2 * np.pi * t_out),
                               atol=1e-5)


@pytest.mark.parametrize("axis, g, omega", [("vertical x", 9.81, 7.0), ("tail axis z", 0.0, 5.0)])
def test_the_relative_equilibrium_on_a_base_spinning_at_a_constant_rate(axis, g, omega):
    """A base spinning at a constant Omega -- about the vertical x under gravity, or about
    the tail's own axis z without it, where the extension springs alone bend the tail off
    the axis: the damped passive tail holds where springs and gravity balance the
    centrifugal load, the generalised force of
    V_cf = -1/2 sum (m_j |Omega x c_j|^2 + Omega^T I_j Omega), solved for here."""
    params = usrt.Parameters(c_dmp=[0.6] * 6, g=g)
    tail = usrt.Tail(params)
    t = np.linspace(0.0, 3.0, 601)
    spin = omega * t
    W = np.array([omega, 0.0, 0.0]) if axis == "vertical x" else np.array([0.0, 0.0, omega])
    base = usrt.BaseMotion(t, rpy=np.c_[0 * t, 0 * t, spin] if axis == "vertical x" else np.c_[spin, 0 * t, 0 * t])
    m = params.mass

    def centrifugal_potential(q):
        k = tail.kinematics(q)
        I = inertias(tail, k["rotations"][1:])
        return -0.5 * sum(mj * np.sum(np.cross(W, c) ** 2) + W @ Ij @ W for mj, c, Ij in zip(m, k["coms"], I))

    def rows(q, h=1e-6):
        grad = np.array([(centrifugal_potential(q + h * e) - centrifugal_potential(q - h * e)) / (2 * h)
                         for e in np.eye(12)])
        return tail.gravity_forces(q) + tail.spring_forces(q) - grad

    rest = tail.solve_unloaded()
    assert np.abs(rest.q).max() > 0.02      # bent off the spin axis at rest
    balance = root(rows, rest.q, tol=1e-13)
    assert np.abs(rows(balance.x)).max() < 1e-8, (balance.message, np.abs(rows(balance.x)).max())
    assert np.abs(balance.x - rest.q).max() > 0.02   # the spin does move the tail
    options = usrt.SimulationOptions(rtol=1e-9, atol=1e-11)
    if axis == "vertical x":   # from rest the tail settles there
        res = tail.simulate_passive(rest.q, np.zeros(12), 3.0, np.linspace(0.0, 3.0, 31), base=base, options=options)
        assert np.abs(res.v[-1]).max() < 1e-4
        assert np.abs(res.q[-1] - balance.x).max() < 1e-5
    else:   # its yaw creeps there over many seconds (Coriolis against a soft mode): started there, it stays
        res = tail.simulate_passive(balance.x, np.zeros(12), 1.0, np.linspace(0.0, 1.0, 11), base=base, options=options)
        assert np.abs(res.q - balance.x).max() < 1e-7 and np.abs(res.v).max() < 1e-6
        moved = tail.simulate_passive(rest.q, np.zeros(12), 1.0, np.linspace(0.0, 1.0, 11), base=base, options=options)
        assert np.abs(moved.q[-1] - rest.q).max() > 0.1   # while from rest it swings out


def test_energy_in_the_base_frame_follows_the_work_of_the_fictitious_forces():
    """Without damping or stops: the energy relative to the base (kinetic, springs) changes by
    the work of gravity and of the fictitious loads, per link
    P = m (g_b - A - Omega' x c - Omega x (Omega x c)) . c' - Omega'^T I w + Omega^T I (Omega x w)
    (c', w the link's motion relative to the base; Coriolis does no work)."""
    params = usrt.Parameters(c_dmp=[0.0] * 6, c1=0.0, k0=0.0)
    tail = usrt.Tail(params)
    relative = usrt.Tail(usrt.Parameters(c_dmp=[0.0] * 6, c1=0.0, k0=0.0, g=0.0))   # energy without gravity
    t = np.linspace(0.0, 0.6, 601)
    base = usrt.BaseMotion(t, position=np.c_[0.03 * np.sin(12 * t), 0.02 * np.cos(7 * t), 0.05 * t ** 2],
                           rpy=np.c_[0.4 * np.sin(9 * t), 0.2 * np.sin(5 * t), 0.5 * t])
    dt = 5e-4
    t_out = np.arange(0.0, 0.5 + dt / 2, dt)
    res = tail.simulate_passive(BENT, np.zeros(12), 0.5, t_out, options=TIGHT, base=base)
    m = params.mass
    energy = np.array([relative.energy(q, v) for q, v in zip(res.q, res.v)])
    power = []
    for k, (q, v) in enumerate(zip(res.q, res.v)):
        pose = base.at(t_out[k])
        g_b = pose.rotation.T @ [-9.81, 0.0, 0.0]
        W, dW, A = pose.angular_velocity, pose.angular_acceleration, pose.acceleration
        c, c_dot, R, w = link_motion(tail, q, v)
        I = inertias(tail, R)
        power.append(sum(mj * (g_b - A - np.cross(dW, cj) - np.cross(W, np.cross(W, cj))) @ vj
                         - dW @ Ij @ wj + W @ Ij @ np.cross(W, wj)
                         for mj, cj, vj, Ij, wj in zip(m, c, c_dot, I, w)))
    power = np.array(power)
    work = np.r_[0.0, np.cumsum((power[1:] + power[:-1]) / 2 * dt)]   # trapezoid
    assert np.abs(work).max() > 0.05                                   # the base does work
    assert np.abs(energy - energy[0] - work).max() < 1e-5 * np.abs(work).max()


def six_joint_newton_euler(tail, q, v, vdot, p, p_dot, p_ddot, rpy, rpy_dot, rpy_ddot, g=9.81):
    """The tail on a base carried by six prescribed joints -- x, y, z slides, then yaw about x,
    pitch about y', roll about z'' -- in a Newton-Euler pass over the whole chain in the
    world: returns the tail's joint torques of gravity and inertia (-the engine's gravity +
    inertia rows) and the wrench on the base about o_1 (base axes)."""
    roll, pitch, yaw = rpy
    d_roll, d_pitch, d_yaw = rpy_dot
    dd_roll, dd_pitch, dd_yaw = rpy_ddot
    Rx, Ry, Rz = rot("x", yaw), rot("y", pitch), rot("z", roll)
    R_b = Rx @ Ry @ Rz
    axes = [np.array([1.0, 0, 0]), Rx @ [0, 1.0, 0], Rx @ Ry @ [0, 0, 1.0]]
    rates, accels = [d_yaw, d_pitch, d_roll], [dd_yaw, dd_pitch, dd_roll]
    omega, alpha = np.zeros(3), np.zeros(3)
    for u, r, a in zip(axes, rates, accels):
        alpha = alpha + a * u + r * np.cross(omega, u)
        omega = omega + r * u
    k = tail.kinematics(q)
    n = tail.n_links
    o = p + k["joints"] @ R_b.T
    c = p + k["coms"] @ R_b.T
    rho, gam = k["pitch_axes"] @ R_b.T, k["yaw_axes"] @ R_b.T
    g_w = np.array([-g, 0.0, 0.0])
    # forward: each link's angular velocity and acceleration, each joint centre's acceleration
    w_links, a_links, a_joint = [], [], []
    w, al, a_o = omega, alpha, np.asarray(p_ddot, float)
    for i in range(n):
        if i > 0:
            r = o[i] - o[i - 1]
            a_o = a_o + np.cross(al, r) + np.cross(w, np.cross(w, r))
        for u, rate, acc in ((rho[i], v[i], vdot[i]), (gam[i], v[n + i], vdot[n + i])):
            al = al + acc * u + rate * np.cross(w, u)
            w = w + rate * u
        w_links.append(w)
        a_links.append(al)
        a_joint.append(a_o)
    # backward: the force and moment each link needs, summed from the tip
    tau = np.zeros(2 * n)
    f_sum, m_sum = np.zeros(3), np.zeros(3)   # m_sum about the world origin
    for i in reversed(range(n)):
        R_i = R_b @ k["rotations"][i + 1]
        I_i = R_i @ np.diag(tail.params.inertia[i]) @ R_i.T
        r = c[i] - o[i]
        a_c = a_joint[i] + np.cross(a_links[i], r) + np.cross(w_links[i], np.cross(w_links[i], r))
        f = tail.params.mass[i] * (a_c - g_w)
        f_sum = f_sum + f
        m_sum = m_sum + I_i @ a_links[i] + np.cross(w_links[i], I_i @ w_links[i]) + np.cross(c[i], f)
        about = m_sum - np.cross(o[i], f_sum)
        tau[i], tau[n + i] = rho[i] @ about, gam[i] @ about
    wrench = -np.r_[R_b.T @ f_sum, R_b.T @ (m_sum - np.cross(p, f_sum))]
    pose = usrt.BasePose(rpy=rpy, position=p, velocity=p_dot, acceleration=R_b.T @ p_ddot,
                         angular_velocity=R_b.T @ omega, angular_acceleration=R_b.T @ alpha)
    return tau, wrench, pose


def test_rows_and_wrench_against_a_six_joint_base_in_the_world(tail, rng):
    for _ in range(6):
        q, v, vdot = rng.uniform(-0.6, 0.6, 12), rng.uniform(-3, 3, 12), rng.uniform(-40, 40, 12)
        base = [rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.uniform(-20, 20, 3),
                rng.uniform(-1.2, 1.2, 3), rng.uniform(-4, 4, 3), rng.uniform(-40, 40, 3)]
        tau, wrench, pose = six_joint_newton_euler(tail, q, v, vdot, *base)
        rows = tail.joint_equations(q, v, vdot, np.zeros((3, 2)), base=pose)
        expected = -tau + tail.spring_forces(q) + tail.damping_forces(q, v)
        np.testing.assert_allclose(rows, expected, rtol=0, atol=1e-11 * max(1.0, np.abs(tau).max()))
        np.testing.assert_allclose(tail.body_wrench(q, v, vdot, base=pose), wrench, rtol=0,
                                   atol=1e-11 * np.abs(wrench).max())
        # the base's motion is in both: without it they differ
        assert np.abs(tail.joint_equations(q, v, vdot, np.zeros((3, 2))) - rows).max() > 1e-3


def test_a_base_that_does_not_cover_the_run_is_refused(tail):
    t = np.linspace(0.0, 0.2, 5)
    short = usrt.BaseMotion(t, position=np.zeros((5, 3)))
    with pytest.raises(ValueError, match=r"base: its motion covers \[0.000000, 0.200000\] s, the run needs"):
        tail.simulate_passive(BENT, np.zeros(12), 0.5, base=short)
    ts = np.linspace(0.0, 0.5, 51)
    q_des = np.zeros((51, 12))
    with pytest.raises(ValueError, match="base: its motion covers"):
        tail.simulate(usrt.Trajectory(ts, q_des=q_des), ts, base=short)
    with pytest.raises(TypeError, match="base: expected a usrt.BaseMotion"):
        tail.simulate_passive(BENT, np.zeros(12), 0.1, base=short.at(0.1))
    moving = usrt.BaseMotion(t, rpy=np.c_[t, 0 * t, 0 * t])
    with pytest.raises(ValueError, match="statics takes a still base"):
        tail.solve_static(tail.cable_displacements(BENT), base=moving)
    with pytest.raises(ValueError, match="statics takes a still base"):
        tail.solve_static(tail.cable_displacements(BENT), base=usrt.BasePose(angular_velocity=[0, 0, 1.0]))
