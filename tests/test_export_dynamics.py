"""MuJoCo simulating the exported tail against the engine (a passive release), the base
reaction against the d'Alembert sum of docs/model.md section 8, and the passive callback's
installation."""

import os

import mujoco
import numpy as np
import pytest

import usrt
from helpers import ROOT
from usrt.export import TailCoordinates, mjcf
from usrt.export.attach import attach
from usrt.export.free_motion import FreeMotion
from usrt.export.passive import passive_callback
from usrt.export.reaction import base_reaction

RELEASE_Q0 = np.radians([10, -8, 12, 6, -10, 9, -12, 9, 7, -11, 8, 10])


def release(params, timestep, exact, t_end=1.0, every=0.01):
    """MuJoCo's passive release from RELEASE_Q0 at rest: q every ``every`` s, (samples, 12)."""
    t_out = np.linspace(0.0, t_end, int(round(t_end / every)) + 1)
    return FreeMotion(params, exact=exact).run(RELEASE_Q0, np.zeros(12), t_out, timestep)


def test_passive_release_agrees_with_the_engine(capsys):
    """1 s from a bent rest shape: MuJoCo RK4 at 0.5 ms with the exact callback against
    tail.simulate_passive (IDA, rtol 1e-10); halving MuJoCo's step changes it by far less
    than the tolerance (converged). The native model's difference is reported."""
    params = usrt.Parameters()
    tail = usrt.Tail(params)
    t = np.linspace(0.0, 1.0, 101)
    ref = tail.simulate_passive(RELEASE_Q0, np.zeros(12), 1.0, t, usrt.SimulationOptions(rtol=1e-10, atol=1e-12))
    exact = release(params, 5e-4, exact=True)
    finer = release(params, 2.5e-4, exact=True)
    native = release(params, 5e-4, exact=False)
    error = np.abs(exact - ref.q).max()
    step_change = np.abs(exact - finer).max()
    native_difference = np.abs(native - ref.q).max()
    with capsys.disabled():
        print(f"\n  passive release over 1 s, max |q_MuJoCo - q_engine|: exact callback (RK4, 0.5 ms) "
              f"{error:.2e} rad (halving the step changes it by {step_change:.2e} rad); "
              f"native model {native_difference:.2e} rad")
    assert error < 1e-4
    assert step_change < 1e-5
    assert np.abs(ref.q).max() > 0.1                    # the tail did swing
    assert native_difference > 10 * error               # the native approximation is visible


def test_free_motion_refuses_output_times_it_cannot_step_to():
    motion = FreeMotion(usrt.Parameters())
    with pytest.raises(ValueError, match="does not divide"):
        motion.run(RELEASE_Q0, np.zeros(12), np.linspace(0.0, 0.1, 11), 3e-3)
    with pytest.raises(ValueError, match="uniform output times from 0"):
        motion.run(RELEASE_Q0, np.zeros(12), [0.0, 0.01, 0.03], 1e-3)
    with pytest.raises(ValueError, match="uniform output times from 0"):
        motion.run(RELEASE_Q0, np.zeros(12), [0.01, 0.02], 1e-3)


def _dalembert(tail, q, v, vdot, g_base, h=1e-4):
    """docs/model.md section 8's body wrench written out: COM accelerations from second
    differences of positions along q(t) = q + v t + vdot t^2 / 2, angular velocities from
    the joint axes, angular accelerations by central differences of them."""
    params = tail.params
    n = params.n_links

    def kin(s):
        return tail.kinematics(q + v * s + 0.5 * vdot * s * s)

    def omegas(s):
        k = kin(s)
        rate = v + vdot * s
        w, out = np.zeros(3), []
        for i in range(n):
            w = w + rate[i] * k["pitch_axes"][i] + rate[n + i] * k["yaw_axes"][i]
            out.append(w)
        return np.array(out)

    k0, kp, km = kin(0.0), kin(h), kin(-h)
    acc = (kp["coms"] - 2 * k0["coms"] + km["coms"]) / h ** 2
    w = omegas(0.0)
    alpha = (omegas(h) - omegas(-h)) / (2 * h)
    force, moment = np.zeros(3), np.zeros(3)
    for j in range(n):
        m = params.mass[j]
        R = k0["rotations"][j + 1]
        inertia = R @ np.diag(params.inertia[j]) @ R.T
        f = m * (g_base - acc[j])
        force += f
        moment += np.cross(k0["coms"][j], f) - (inertia @ alpha[j] + np.cross(w[j], inertia @ w[j]))
    return force, moment


def test_base_reaction_is_the_dalembert_sum(tail, rng):
    params = usrt.Parameters()
    model = mujoco.MjModel.from_xml_string(mjcf(params))
    g = np.array([-params.g, 0.0, 0.0])
    for _ in range(5):
        q, v, vdot = rng.uniform(-0.5, 0.5, 12), rng.uniform(-4, 4, 12), rng.uniform(-60, 60, 12)
        force, moment = base_reaction(model, q, v, vdot)
        f_ref, m_ref = _dalembert(tail, q, v, vdot, g)
        assert np.abs(force - f_ref).max() < 1e-5 * max(1.0, np.abs(f_ref).max())
        assert np.abs(moment - m_ref).max() < 1e-5 * max(1.0, np.abs(m_ref).max())
    # statics, exactly: the weight and its moment
    q = rng.uniform(-0.5, 0.5, 12)
    force, moment = base_reaction(model, q, np.zeros(12), np.zeros(12))
    coms = tail.kinematics(q)["coms"]
    assert np.abs(force - params.mass.sum() * g).max() < 1e-12
    assert np.abs(moment - sum(np.cross(c, m * g) for c, m in zip(coms, params.mass))).max() < 1e-12


def test_base_reaction_on_a_robot_is_in_base_axes(tail, rng):
    """The tail at a tilted site of a still robot: the reaction in base axes is the
    d'Alembert sum with gravity g_b = R_b^T (0, 0, -g); the robot's state comes from data."""
    robot = os.path.join(ROOT, "tests", "data", "quadruped", "quadruped.xml")
    out = os.path.join(ROOT, "tests", "data", "quadruped", "combined.xml")   # not written: assets resolve here
    spec = mujoco.MjSpec.from_string(attach(robot, "tail_mount", out))
    spec.modelfiledir = os.path.dirname(out)
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[3:7] = [np.cos(0.2), 0.0, np.sin(0.2), 0.0]    # torso pitched by 0.4 rad
    mujoco.mj_kinematics(model, data)                         # held still: qvel = qacc = 0
    coords = TailCoordinates(model, 6)
    R_b = data.xmat[coords.base].reshape(3, 3)
    g_b = R_b.T @ model.opt.gravity
    q, v, vdot = rng.uniform(-0.4, 0.4, 12), rng.uniform(-3, 3, 12), rng.uniform(-40, 40, 12)
    force, moment = base_reaction(model, q, v, vdot, data=data)
    f_ref, m_ref = _dalembert(tail, q, v, vdot, g_b)
    assert np.abs(force - f_ref).max() < 1e-5 * np.abs(f_ref).max()
    assert np.abs(moment - m_ref).max() < 1e-5 * np.abs(m_ref).max()
    assert np.abs(g_b - [-9.81, 0.0, 0.0]).max() > 1.0     # the tilt matters


def test_callback_dispatch_per_model_and_previous_callback(tail):
    """Two tails in two models and a user's own callback: each model gets its tail's forces
    and the user's, and uninstalling restores the user's callback alone."""
    params = usrt.Parameters()
    calls = []

    def users(model, data):
        calls.append(model)

    a = mujoco.MjModel.from_xml_string(mjcf(params, prefix="a_", actuators="none"))
    b = mujoco.MjModel.from_xml_string(mjcf(params, prefix="b_", actuators="none"))
    plain = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><joint/><geom size='1'/></body>"
                                           "</worldbody></mujoco>")
    mujoco.set_mjcb_passive(users)   # after compiling: see passive_callback's note
    try:
        q = np.radians(np.linspace(-30, 30, 12))
        with passive_callback(a, params, "a_"), passive_callback(b, params, "b_"):
            with pytest.raises(ValueError, match="already installed"):
                passive_callback(a, params, "a_")
            for model, prefix in ((a, "a_"), (b, "b_")):
                data = mujoco.MjData(model)
                coords = TailCoordinates(model, 6, prefix)
                coords.set_state(data, q)
                mujoco.mj_forward(model, data)
                assert np.abs(data.qfrc_passive[coords.dof] - tail.spring_forces(q)).max() < 1e-10
            mujoco.mj_forward(plain, mujoco.MjData(plain))   # a model without a tail is left alone
            assert calls[-1] is plain and mujoco.get_mjcb_passive() is not users
        assert mujoco.get_mjcb_passive() is users
    finally:
        mujoco.set_mjcb_passive(None)
    assert any(m is a for m in calls) and any(m is b for m in calls)


def test_callback_respects_the_spring_and_damper_disable_flags(tail):
    params = usrt.Parameters()
    model = mujoco.MjModel.from_xml_string(mjcf(params, actuators="none"))
    data = mujoco.MjData(model)
    coords = TailCoordinates(model, 6)
    q, v = np.radians(np.linspace(-20, 25, 12)), np.linspace(-2, 2, 12)
    coords.set_state(data, q, v)
    with passive_callback(model, params):
        model.opt.disableflags = mujoco.mjtDisableBit.mjDSBL_SPRING
        mujoco.mj_forward(model, data)
        assert np.abs(data.qfrc_passive[coords.dof] - tail.damping_forces(q, v)).max() < 1e-12
        model.opt.disableflags = mujoco.mjtDisableBit.mjDSBL_DAMPER
        mujoco.mj_forward(model, data)
        assert np.abs(data.qfrc_passive[coords.dof] - tail.spring_forces(q)).max() < 1e-10


def test_base_reaction_is_the_engines_body_wrench(tail, rng):
    """MuJoCo's base reaction and tail.body_wrench, for the same motion: alone, and at the
    tilted site of a still robot, whose gravity in base axes the engine takes from the base's
    orientation in usrt's world (x up: MuJoCo's world turned by Ry(90 deg))."""
    from scipy.spatial.transform import Rotation

    model = mujoco.MjModel.from_xml_string(mjcf(usrt.Parameters()))
    for _ in range(5):
        q, v, vdot = rng.uniform(-0.6, 0.6, 12), rng.uniform(-4, 4, 12), rng.uniform(-60, 60, 12)
        wrench = np.r_[base_reaction(model, q, v, vdot)]
        np.testing.assert_allclose(tail.body_wrench(q, v, vdot), wrench, rtol=0, atol=1e-11 * np.abs(wrench).max())
    robot = os.path.join(ROOT, "tests", "data", "quadruped", "quadruped.xml")
    spec = mujoco.MjSpec.from_string(attach(robot, "tail_mount", os.path.join(ROOT, "tests", "data", "quadruped",
                                                                               "combined.xml")))
    spec.modelfiledir = os.path.join(ROOT, "tests", "data", "quadruped")
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[3:7] = [np.cos(0.3), 0.2 * np.sin(0.3), np.sin(0.3), 0.0]
    data.qpos[3:7] /= np.linalg.norm(data.qpos[3:7])
    mujoco.mj_kinematics(model, data)
    R_mujoco = data.xmat[TailCoordinates(model, 6).base].reshape(3, 3)
    R_usrt = np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]]) @ R_mujoco   # Ry(90 deg): MuJoCo's z up to usrt's x
    x, y, z, w = Rotation.from_matrix(R_usrt).as_quat()
    pose = usrt.BasePose(orientation=[w, x, y, z])
    q, v, vdot = rng.uniform(-0.4, 0.4, 12), rng.uniform(-3, 3, 12), rng.uniform(-40, 40, 12)
    wrench = np.r_[base_reaction(model, q, v, vdot, data=data)]
    np.testing.assert_allclose(tail.body_wrench(q, v, vdot, base=pose), wrench, rtol=0, atol=1e-10 * np.abs(wrench).max())
    assert np.abs(tail.body_wrench(q, v, vdot) - wrench).max() > 0.5   # the tilt is in it


def test_base_reaction_on_a_moving_robot_is_the_engines_wrench_on_that_base(tail, rng):
    """The robot's free joint given a velocity and an acceleration: MuJoCo's reaction and
    the engine's wrench on a BasePose carrying the tail base body's motion, read from
    MuJoCo (mj_objectVelocity, mj_objectAcceleration in the body's own axes, which are
    usrt's base axes). MuJoCo's linear acceleration is the accelerometer's, a - g: the
    base's A is that plus gravity in base axes."""
    from scipy.spatial.transform import Rotation

    robot = os.path.join(ROOT, "tests", "data", "quadruped", "quadruped.xml")
    spec = mujoco.MjSpec.from_string(attach(robot, "tail_mount", os.path.join(ROOT, "tests", "data", "quadruped",
                                                                               "combined.xml")))
    spec.modelfiledir = os.path.join(ROOT, "tests", "data", "quadruped")
    model = spec.compile()
    b = TailCoordinates(model, 6).base
    for _ in range(4):
        data = mujoco.MjData(model)
        quat = rng.normal(size=4)
        data.qpos[3:7] = quat / np.linalg.norm(quat)
        data.qvel[:6] = np.r_[rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3)]
        data.qacc[:6] = np.r_[rng.uniform(-10, 10, 3), rng.uniform(-30, 30, 3)]
        q, v, vdot = rng.uniform(-0.4, 0.4, 12), rng.uniform(-3, 3, 12), rng.uniform(-40, 40, 12)
        wrench = np.r_[base_reaction(model, q, v, vdot, data=data)]
        # the base's motion as MuJoCo has it, with the tail in the same state
        d = mujoco.MjData(model)
        d.qpos[:], d.qvel[:], d.qacc[:] = data.qpos, data.qvel, data.qacc
        TailCoordinates(model, 6).set_state(d, q, v)
        mujoco.mj_fwdPosition(model, d)
        mujoco.mj_fwdVelocity(model, d)
        d.qacc[:6] = data.qacc[:6]
        mujoco.mj_rnePostConstraint(model, d)
        velocity, acceleration = np.zeros(6), np.zeros(6)
        mujoco.mj_objectVelocity(model, d, mujoco.mjtObj.mjOBJ_BODY, b, velocity, 1)
        mujoco.mj_objectAcceleration(model, d, mujoco.mjtObj.mjOBJ_BODY, b, acceleration, 1)
        R_mujoco = d.xmat[b].reshape(3, 3)
        g_b = R_mujoco.T @ model.opt.gravity
        R_usrt = np.array([[0.0, 0, 1], [0, 1, 0], [-1, 0, 0]]) @ R_mujoco   # MuJoCo's z up to usrt's x
        x, y, z, w = Rotation.from_matrix(R_usrt).as_quat()
        pose = usrt.BasePose(orientation=[w, x, y, z], angular_velocity=velocity[:3],
                             angular_acceleration=acceleration[:3], acceleration=acceleration[3:] + g_b)
        np.testing.assert_allclose(tail.body_wrench(q, v, vdot, base=pose), wrench, rtol=0,
                                   atol=1e-10 * np.abs(wrench).max())
        still = usrt.BasePose(orientation=[w, x, y, z])
        assert np.abs(tail.body_wrench(q, v, vdot, base=still) - wrench).max() > 0.1   # the motion is in it
