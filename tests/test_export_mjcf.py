"""The MJCF export against the engine: sites, frames, cable lengths, mass matrix, bias,
gravity, springs and damping (exact callback and native model), and the cable servos
holding a static solution."""

import sys
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

import usrt
from usrt.control import ActuationModule
from usrt.export import TailCoordinates, mjcf, names
from usrt.export.actuators import cable_servos, hold_controls
from usrt.export.passive import passive_callback


def compiled(params=None, **kwargs):
    model = mujoco.MjModel.from_xml_string(mjcf(params, **kwargs))
    return model, mujoco.MjData(model)


def random_configurations(rng, count, scale=0.6):
    """Random q, some of them with joints beyond the stop (35 deg)."""
    return [rng.uniform(-scale, scale, 12) for _ in range(count)]


def at(model, data, coords, q, v=None):
    coords.set_state(data, q, np.zeros(12) if v is None else v)
    mujoco.mj_forward(model, data)


def site(model, data, name):
    return data.site_xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)]


def test_every_site_and_link_frame_is_the_engines(tail, rng):
    model, data = compiled()
    coords = TailCoordinates(model, 6)
    nm = names("tail_", 6, [3, 6])
    worst = 0.0
    for q in random_configurations(rng, 20):
        at(model, data, coords, q)
        k = tail.kinematics(q)
        pairs = [(nm["disks"][i], k["disks"][i]) for i in range(7)]
        pairs += [(nm["holes"][i][j], k["holes"][i, j]) for i in range(7) for j in range(3)]
        pairs += [(nm["coms"][i], k["coms"][i]) for i in range(6)]
        pairs += [(nm["spring_lower"][i], k["spring_lower"][i]) for i in range(6)]
        pairs += [(nm["spring_upper"][i], k["spring_upper"][i]) for i in range(6)]
        pairs += [(nm["tip"], k["disks"][6])]
        for name, expected in pairs:
            worst = max(worst, np.abs(site(model, data, name) - expected).max())
        for i, link in enumerate(nm["links"]):
            b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link)
            assert np.abs(data.xpos[b] - k["joints"][i]).max() < 1e-12
            assert np.abs(data.xmat[b].reshape(3, 3) - k["rotations"][i + 1]).max() < 1e-12
            assert np.abs(data.xipos[b] - k["coms"][i]).max() < 1e-12
    assert worst < 1e-12


def test_cable_tendon_lengths_are_the_rest_length_plus_the_displacement(tail, rng):
    model, data = compiled()
    coords = TailCoordinates(model, 6)
    nm = names("tail_", 6, [3, 6])
    for q in random_configurations(rng, 20):
        at(model, data, coords, q)
        delta = tail.cable_displacements(q)
        for k, tie in enumerate([3, 6]):
            for j in range(3):
                t = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, nm["cables"][j][k])
                assert abs(data.ten_length[t] - tie * 0.08 - delta[j, k]) < 1e-12
                assert data.sensor(f"{nm['cables'][j][k]}_length").data[0] == data.ten_length[t]


def test_mass_matrix_and_velocity_terms_are_the_engines(tail, rng):
    model, data = compiled()
    coords = TailCoordinates(model, 6)
    full = np.zeros((model.nv, model.nv))
    for q in random_configurations(rng, 10):
        v = rng.uniform(-3, 3, 12)
        at(model, data, coords, q)
        mujoco.mj_fullM(model, data, full)
        assert np.abs(coords.matrix(full) - tail.mass_matrix(q)).max() < 1e-12
        gravity_bias = data.qfrc_bias[coords.dof].copy()
        assert np.abs(-gravity_bias - tail.gravity_forces(q)).max() < 1e-10
        at(model, data, coords, q, v)
        # MuJoCo's bias is Coriolis + centrifugal - gravity; the engine's h excludes gravity
        assert np.abs(data.qfrc_bias[coords.dof] - gravity_bias - tail.bias_forces(q, v)).max() < 1e-10


def test_exact_callback_gives_the_engines_spring_stop_and_damping_moments(tail, rng):
    params = usrt.Parameters()
    model, data = compiled(params, actuators="none")
    coords = TailCoordinates(model, 6)
    beyond = 0
    with passive_callback(model, params):
        for q in random_configurations(rng, 30, scale=0.75):
            v = rng.uniform(-3, 3, 12)
            beyond += np.any(np.cos(q[:6]) * np.cos(q[6:]) < np.cos(params.beta_lim))
            at(model, data, coords, q)
            assert np.abs(data.qfrc_passive[coords.dof] - tail.spring_forces(q)).max() < 1e-10
            spring = data.qfrc_passive[coords.dof].copy()
            at(model, data, coords, q, v)
            assert np.abs(data.qfrc_passive[coords.dof] - spring - tail.damping_forces(q, v)).max() < 1e-10
    assert beyond >= 10   # the stops were exercised
    # uninstalled: MuJoCo's native approximation again, which differs
    at(model, data, coords, q, v)
    assert np.abs(data.qfrc_passive[coords.dof] - tail.spring_forces(q) - tail.damping_forces(q, v)).max() > 1e-3


def test_callback_is_exact_near_the_straight_tail(tail):
    """beta / sin(beta) by its series near beta = 0: no loss of accuracy there."""
    params = usrt.Parameters()
    model, data = compiled(params, actuators="none")
    coords = TailCoordinates(model, 6)
    with passive_callback(model, params):
        for scale in (0.0, 1e-9, 1e-6, 1e-4, 1e-3, 2e-3):
            q = scale * np.linspace(-1, 1, 12)
            at(model, data, coords, q)
            assert np.abs(data.qfrc_passive[coords.dof] - tail.spring_forces(q)).max() < 1e-13


def test_native_extension_springs_are_exact_with_negative_stiffness_and_pretension(rng):
    """Native tendons carry k (L - L_spg0) + F_spg0 exactly: springlength L_spg0 - F_spg0 / k,
    and for k = 0 a constant-force actuator."""
    params = usrt.Parameters(k_ex=[700.8, -60.0, 342.4, 0.0, 115.1, 0.0], f_spg0=0.4, k_cp=[0.0] * 6,
                             c_dmp=[0.0] * 6, beta_lim=1.5)
    tail = usrt.Tail(params)
    model, data = compiled(params, actuators="none")
    assert model.nu == 2   # the pretension of joints 4 and 6
    coords = TailCoordinates(model, 6)
    for q in random_configurations(rng, 10):
        at(model, data, coords, q)
        total = data.qfrc_passive[coords.dof] + data.qfrc_actuator[coords.dof]
        assert np.abs(total - tail.spring_forces(q)).max() < 1e-10


def test_native_compression_spring_error_is_the_stated_third_order_term(tail, rng):
    """Native hinge stiffness minus the exact law is k_cp (phi theta^2, phi^2 theta) / 3
    (the comment in the file), up to O(beta^5); the extension springs are exact."""
    params = usrt.Parameters()
    model, data = compiled(params, actuators="none")
    coords = TailCoordinates(model, 6)
    assert "k_cp (phi theta^2, phi^2 theta) / 3 + O(beta^5)" in " ".join(mjcf(params, actuators="none").split())
    k = params.k_cp[0]
    direction = rng.uniform(-1, 1, 12)
    remainders = []
    for scale in (0.2, 0.1, 0.05):
        q = scale * direction
        at(model, data, coords, q)
        error = data.qfrc_passive[coords.dof] - tail.spring_forces(q)
        phi, theta = q[:6], q[6:]
        stated = -k * np.concatenate([phi * theta ** 2, phi ** 2 * theta]) / 3
        remainders.append(np.abs(error - stated).max())
        assert np.abs(error).max() > 10 * remainders[-1]        # the stated term dominates
    # the remainder is fifth order: halving the angles divides it by 2^5
    for a, b in zip(remainders, remainders[1:]):
        assert 24 < a / b < 40


def test_native_damping_differs_by_the_yaw_rate_term(tail, rng):
    """MuJoCo's c_dmp on both hinges minus the exact law is c_dmp sin^2(phi) theta' on yaw."""
    params = usrt.Parameters()
    model, data = compiled(params, actuators="none")
    coords = TailCoordinates(model, 6)
    for q in random_configurations(rng, 5, scale=0.4):   # within the stops
        v = rng.uniform(-3, 3, 12)
        at(model, data, coords, q)
        spring = data.qfrc_passive[coords.dof].copy()
        at(model, data, coords, q, v)
        native = data.qfrc_passive[coords.dof] - spring
        difference = native - tail.damping_forces(q, v)
        expected = np.concatenate([np.zeros(6), -0.1 * np.sin(q[:6]) ** 2 * v[6:]])
        assert np.abs(difference - expected).max() < 1e-12


def test_servos_hold_a_static_solution(tail):
    """At the engine's static solution, the servo controls from hold_controls make the
    taut cables pull with the engine's tensions, the slack ones not at all, and MuJoCo
    (exact callback) finds no acceleration."""
    params = usrt.Parameters()
    q_target = np.zeros(12)
    q_target[:6], q_target[6:] = np.radians(6.0), np.radians(-14.0)
    r = tail.solve_static(tail.cable_displacements(q_target))
    assert r.converged and r.physical
    module = ActuationModule().validate(2)
    servos = cable_servos(params, module)
    model, data = compiled(params, module=module)
    coords = TailCoordinates(model, 6)
    data.ctrl[:] = hold_controls(params, servos, r.delta, r.T, r.taut, module.slack_margin)
    full = np.zeros((model.nv, model.nv))
    with passive_callback(model, params):
        at(model, data, coords, r.q)
        mujoco.mj_fullM(model, data, full)
        residual = coords.matrix(full) @ data.qacc[coords.dof]
        assert np.abs(residual).max() < 1e-8
        for a, s in enumerate(servos):
            tension = r.T[s.cable - 1, s.segment - 1]
            taut = s.cable in r.taut[s.segment - 1]
            assert data.actuator_force[a] == pytest.approx(-tension if taut else 0.0, abs=1e-9)
            assert data.sensor(f"tail_cable{s.cable}_{s.segment}_force").data[0] == data.actuator_force[a]


def settling(tail, timestep, steps):
    """Servos holding the static solution of the sweep's start (theta = 15 deg), the tail
    released 0.02 rad away from it, exact callback, implicitfast: the deviation from the
    solution after each step (stopping once it exceeds 0.5 rad: MuJoCo resets a diverged
    state) and the final actuator forces."""
    params = usrt.Parameters()
    q_target = np.zeros(12)
    q_target[6:] = np.radians(15.0)
    r = tail.solve_static(tail.cable_displacements(q_target))
    module = ActuationModule().validate(2)
    model, data = compiled(params, module=module)
    assert model.opt.timestep == 0.0005 and model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    model.opt.timestep = timestep
    coords = TailCoordinates(model, 6)
    data.ctrl[:] = hold_controls(params, cable_servos(params, module), r.delta, r.T, r.taut, module.slack_margin)
    coords.set_state(data, r.q + 0.02, np.zeros(12))
    deviation = []
    with passive_callback(model, params):
        for _ in range(steps):
            mujoco.mj_step(model, data)
            deviation.append(np.abs(coords.q(data) - r.q).max())
            if deviation[-1] > 0.5:
                break
    return np.array(deviation), data.actuator_force.copy()


def test_servos_settle_on_the_static_solution_at_the_files_timestep(tail):
    """At the file's 0.5 ms the tail comes to the engine's static solution (the servos
    pull-only, the follower slack)."""
    deviation, force = settling(tail, 0.0005, 2000)
    assert deviation[-1] < 1e-5
    assert np.abs(force).max() <= 500.0 and (force <= 0).all()


def test_servos_do_not_settle_at_a_robots_usual_2_ms(tail):
    """The README's warning: the stiff servos need the short step; at 2 ms it diverges."""
    deviation, _ = settling(tail, 0.002, 500)
    assert deviation.max() > 0.5


def test_servo_gains_are_the_drive_loop_referred_to_the_cable(tmp_path):
    """From a module file's spool radius, gear ratio and torque limit and the drive's loop
    (firmware_sim.MotorModel): kp = J w^2 (N/r)^2, kv = 2 zeta J w (N/r)^2, T_max = tau N / r."""
    from firmware_sim import MotorModel

    path = tmp_path / "module.toml"
    path.write_text("[defaults]\nspool_radius = 0.012\ngear_ratio = 20.0\ntorque_limit = 0.3\n")
    module = ActuationModule.from_toml(str(path))
    motor = MotorModel(rotor_inertia=3e-5, bandwidth_hz=25.0, damping_ratio=0.8)
    w, n_over_r = 2 * np.pi * 25.0, 20.0 / 0.012
    for servo in cable_servos(usrt.Parameters(), module, motor):
        assert servo.kp == pytest.approx(3e-5 * w * w * n_over_r ** 2, rel=1e-14)
        assert servo.kv == pytest.approx(2 * 0.8 * 3e-5 * w * n_over_r ** 2, rel=1e-14)
        assert servo.force_limit == pytest.approx(0.3 * n_over_r, rel=1e-14)
    model = mujoco.MjModel.from_xml_string(mjcf(module=module, motor_model=motor))
    a = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "tail_m5")
    assert model.actuator_gainprm[a, 0] == pytest.approx(3e-5 * w * w * n_over_r ** 2, rel=1e-14)
    assert model.actuator_biasprm[a, 2] == pytest.approx(-2 * 0.8 * 3e-5 * w * n_over_r ** 2, rel=1e-14)
    assert list(model.actuator_forcerange[a]) == [-0.3 * n_over_r, 0.0]
    assert model.actuator_trnid[a, 0] == mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, "tail_cable2_2")


def test_control_range_covers_the_stop_free_displacements(tail, rng):
    """Random shapes within the stops have cable lengths inside each servo's range, and
    the range's ends are reached by some shape at the stops (to within the sampling)."""
    params = usrt.Parameters()
    servos = cable_servos(params, ActuationModule().validate(2))
    lengths = []
    for _ in range(300):
        beta = params.beta_lim * np.sqrt(rng.uniform(0, 1, 6))
        psi = rng.uniform(0, 2 * np.pi, 6)
        q = np.concatenate([np.arctan2(np.sin(beta) * np.cos(psi), np.cos(beta)),
                            -np.arcsin(np.sin(beta) * np.sin(psi))])
        lengths.append(tail.cable_displacements(q) + np.array([3, 6]) * params.l_h2h0)
    lengths = np.array(lengths)
    for s in servos:
        column = lengths[:, s.cable - 1, s.segment - 1]
        assert s.ctrl_range[0] <= column.min() and column.max() <= s.ctrl_range[1] - 0.002
        # every joint at the same bend reaches an end: the extremes are not loose
        span = s.ctrl_range[1] - 0.002 - s.ctrl_range[0]
        assert column.max() - column.min() > 0.5 * span


def test_names_are_prefixed_so_two_tails_share_a_model():
    """Two exports with different prefixes side by side in one model compile (no name
    collides) and every named element carries its prefix."""
    a = ET.fromstring(mjcf(prefix="left_"))
    b = ET.fromstring(mjcf(prefix="right_"))
    for root, prefix in ((a, "left_"), (b, "right_")):
        named = [e.get("name") for e in root.iter() if e.get("name")]
        classes = [e.get("class") for e in root.iter() if e.get("class")]
        assert named and all(n.startswith(prefix) for n in named + classes)
    combined = a
    for section in ("default", "tendon", "actuator", "sensor"):
        combined.find(section).extend(list(b.find(section)))
    combined.find("worldbody").extend(list(b.find("worldbody")))
    model = mujoco.MjModel.from_xml_string(ET.tostring(combined, encoding="unicode"))
    assert model.njnt == 24 and model.nu == 12
    TailCoordinates(model, 6, "left_"), TailCoordinates(model, 6, "right_")


def test_mjcf_needs_no_mujoco(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)   # import mujoco now fails
    text = mjcf()
    assert text.startswith("<mujoco") and "tail_cable3_2" in text


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="actuators"):
        mjcf(actuators="motor")
    with pytest.raises(ValueError, match="prefix"):
        mjcf(prefix=3)
    model, _ = compiled()
    with pytest.raises(ValueError, match="joint 'other_pitch1'"):
        TailCoordinates(model, 6, "other_")
