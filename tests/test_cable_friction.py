"""Cable friction in the routing holes (docs/model.md section 10) from Python: the parameters,
the capstan law against wrap angles recomputed from the holes, mu = 0 as the frictionless
model bit for bit (statics and a dynamic run), the motor work over a closed cycle (static
and dynamic, against the energy balance), and usrt-run's motor-tension columns and
setpoints."""

import os

import numpy as np
import pytest

import usrt
from helpers import EXAMPLES, csv_rows, wrap_angles
from usrt import _core
from usrt.cli import main
from usrt.run_trajectory import run
from usrt.trajectory_file import read_trajectory

HYSTERESIS = os.path.join(EXAMPLES, "hysteresis.csv")
MU = 0.15


def flat(a):
    """(steps, 3, S) -> (steps, 3 S) in the engine's row order 3 k + j."""
    return np.asarray(a).transpose(0, 2, 1).reshape(len(a), -1)


def test_the_parameters_are_fields_and_are_checked():
    p = _core.Parameters()
    assert p.mu_cable == 0.0 and p.v_eps == pytest.approx(1e-3)
    assert {"mu_cable", "v_eps"} <= set(_core.Parameters.field_names)
    assert _core.Parameters(**_core.Parameters(mu_cable=0.2, v_eps=2e-3).to_dict()).mu_cable == 0.2
    with pytest.raises(ValueError, match="mu_cable"):
        _core.Parameters(mu_cable=-0.1)
    with pytest.raises(ValueError, match="v_eps"):
        p.v_eps = 0.0
    assert p.v_eps == pytest.approx(1e-3), "a refused value leaves the object unchanged"


def test_motor_and_chord_tensions_follow_the_capstan_law():
    tail = usrt.Tail(_core.Parameters(mu_cable=MU))
    rng = np.random.default_rng(4)
    q = rng.uniform(-0.3, 0.3, tail.nq)
    T = np.array([[3.0, 1.0], [0.5, 6.0], [2.0, 0.0]])
    rate = np.array([[-2e-3, 5e-4], [1e-3, -4e-3], [0.0, 2e-3]])
    out = tail.cable_tensions(q, T, delta_rate=rate)
    psi = wrap_angles(tail, q)
    assert np.allclose(out["wrap_angles"], psi, atol=1e-12)
    s = -np.tanh(rate / tail.params.v_eps)
    for k, end in enumerate(tail.params.tie_off):
        for j in range(3):
            wrap_from = np.cumsum(psi[:end, j][::-1])[::-1]  # disk i up to the tie-off
            assert out["motor"][j, k] == pytest.approx(T[j, k] * np.exp(s[j, k] * MU * wrap_from[0]), rel=1e-12)
            chords = out["chords"][:, j, k]
            expected = T[j, k] * np.exp(s[j, k] * MU * np.append(wrap_from[1:], 0.0))
            assert np.allclose(chords[:end], expected, rtol=1e-12)
            assert np.isnan(chords[end:]).all()
    # still cables, or no friction: every chord and motor carries T
    still = tail.cable_tensions(q, T)
    assert np.array_equal(still["motor"], T)
    frictionless = usrt.Tail().cable_tensions(q, T, delta_rate=rate)
    assert np.array_equal(frictionless["motor"], T)


def test_zero_friction_is_bit_for_bit_the_frictionless_model():
    traj = read_trajectory(HYSTERESIS, 6, 2)
    default, zero = usrt.Tail(), usrt.Tail(_core.Parameters(mu_cable=0.0, v_eps=0.05))
    delta = np.array([default.cable_displacements(q) for q in traj.q_des[::10]])
    a = default.static_trajectory(delta)
    b = zero.static_trajectory(delta, t=traj.t[::10])  # rates given, and ignored
    assert np.array_equal(a.q, b.q) and np.array_equal(a.T, b.T)
    assert np.array_equal(b.motor_tensions, b.T)
    trajectory = _core.Trajectory(traj.t, q_des=traj.q_des)
    t_out = traj.t[::20]
    ra, rb = default.simulate(trajectory, t_out), zero.simulate(trajectory, t_out)
    assert np.array_equal(ra.q, rb.q) and np.array_equal(ra.v, rb.v) and np.array_equal(ra.T, rb.T)
    assert np.array_equal(rb.motor_tensions, rb.T)
    assert ra.stats == rb.stats


def test_a_static_pull_and_release_loops_with_friction_only():
    loops = {}
    for mu in (0.0, MU):
        sol = run(HYSTERESIS, "static", params=_core.Parameters(mu_cable=mu))
        assert sol.solved.all()
        Tm, d = flat(sol.motor_tensions), flat(sol.delta)
        work = -np.sum(0.5 * (Tm[1:] + Tm[:-1]) * np.diff(d, axis=0))  # the motors' work on the tail
        half = len(sol) // 2
        pulled = -np.sum((0.5 * (Tm[1:] + Tm[:-1]) * np.diff(d, axis=0))[:half])
        loops[mu] = work / pulled
        # the same command on the way out and back: sample s and its mirror
        s, back = 250, len(sol) - 1 - 250
        assert np.allclose(sol.q_des[s], sol.q_des[back], atol=1e-12)
        if mu == 0:
            assert np.array_equal(sol.motor_tensions, sol.T)
            assert np.allclose(sol.T[s], sol.T[back], atol=1e-8)
        else:
            assert sol.motor_tensions[s].sum() > sol.motor_tensions[back].sum() + 0.5
    assert abs(loops[0.0]) < 1e-9, "no friction: the potential comes back"
    assert loops[MU] > 0.1, "friction: a quarter of the work put in is lost"


@pytest.mark.parametrize("mu", [0.0, MU])
def test_a_dynamic_run_balances_energy_and_dissipates_with_friction(mu):
    traj = read_trajectory(HYSTERESIS, 6, 2)
    tail = usrt.Tail(_core.Parameters(mu_cable=mu))
    t_out = np.linspace(0.0, 1.0, 4001)
    res = tail.simulate(_core.Trajectory(traj.t, q_des=traj.q_des), t_out)
    q, v, Tm = res.q, res.v, flat(res.motor_tensions)
    rate = np.array([tail.cable_jacobian(q[s]) @ v[s] for s in range(len(res))])
    motor = np.trapezoid(-np.sum(Tm * rate, axis=1), res.t)
    damping = np.trapezoid([-tail.damping_forces(q[s], v[s]) @ v[s] for s in range(len(res))], res.t)
    stored = tail.energy(q[-1], v[-1]) - tail.energy(q[0], v[0])
    friction = motor - damping - stored
    if mu == 0:
        assert np.array_equal(Tm, flat(res.T))
        assert abs(friction) < 2e-3 * motor
    else:
        assert friction > 0.2 * motor
        taut = flat(res.T) > 1e-6
        assert (Tm[taut] > 0).all()


def test_usrt_run_writes_motor_tensions_and_feeds_them_forward(tmp_path, capsys):
    params = tmp_path / "friction.toml"
    params.write_text(f"mu_cable = {MU}\n")
    out = tmp_path / "out"
    assert main(["--trajectory", HYSTERESIS, "--params", str(params), "--out", str(out)]) == 0, \
        capsys.readouterr().err
    rows = csv_rows(out / "solution.csv")
    col = lambda name: np.array([float(r[name]) for r in rows])
    T, Tm = col("T2_2"), col("Tm2_2")
    assert (Tm > T).any() and (Tm < T).any(), "pulled in, the motor pulls more; paid out, less"
    sol = usrt.Solution.read(str(out))
    assert sol.params.mu_cable == MU
    assert np.allclose(sol.motor_tensions[:, 1, 1], Tm)
    # the torque feed-forward holds the motor tension: -direction * Tm * spool radius / gear ratio
    setpoints = csv_rows(out / "setpoints.csv")
    module = sol.summary["module"]["motors"]
    from usrt.control import ActuationModule

    motors = {m.name: m for m in ActuationModule().motors}
    name = next(n for n in module if motors[n].segment == 2 and motors[n].cable == 2)
    m = motors[name]
    torque = np.array([float(r[f"{name}_torque"]) for r in setpoints])
    taut = np.array([float(r["Tm2_2"]) > 0 for r in rows]) & np.array(["2" in r["pair_2"] for r in rows])
    assert np.allclose(torque[taut], -m.direction * Tm[taut] * m.spool_radius / m.gear_ratio, rtol=1e-6, atol=1e-9)


def test_the_figures_draw_the_motor_tensions(tmp_path):
    pytest.importorskip("matplotlib", reason="the figures need matplotlib (the plot extra)")
    from usrt import plots

    traj = read_trajectory(HYSTERESIS, 6, 2)
    traj.t, traj.q_des, traj.lines = traj.t[::20], traj.q_des[::20], traj.lines[::20]
    solutions = [(f"mu = {mu:g}", run(traj, "static", params=_core.Parameters(mu_cable=mu))) for mu in (0.0, MU)]
    written = plots.time_histories(str(tmp_path) + "/", solutions[1][1], "hysteresis")
    assert os.path.getsize(tmp_path / "tensions.png") > 0 and str(tmp_path / "tensions.png") in written
    path = plots.motor_tension_loops(str(tmp_path / "loops.png"), solutions, "hysteresis")
    assert os.path.getsize(path) > 0


def test_a_solution_written_before_the_motor_tensions_reads_back(tmp_path):
    traj = read_trajectory(HYSTERESIS, 6, 2)
    traj.t, traj.q_des, traj.lines = traj.t[::50], traj.q_des[::50], traj.lines[::50]
    folder = tmp_path / "run"
    run(traj, "static").write(str(folder))
    path = folder / "solution.csv"
    lines = path.read_text().splitlines()
    header = lines[2].split(",")
    keep = [i for i, name in enumerate(header) if not name.startswith("Tm")]
    units = lines[1][len("# units: "):].split(",")
    old = [lines[0], "# units: " + ",".join(units[i] for i in keep)]
    old += [",".join(row.split(",")[i] for i in keep) for row in lines[2:]]
    path.write_text("\n".join(old) + "\n")
    sol = usrt.Solution.read(str(folder))
    assert np.array_equal(sol.motor_tensions, sol.T, equal_nan=True)


def test_with_friction_a_cable_goes_slack_when_its_tie_off_tension_reaches_zero():
    traj = read_trajectory(HYSTERESIS, 6, 2)
    tail = usrt.Tail(_core.Parameters(mu_cable=MU))
    trajectory = _core.Trajectory(traj.t, q_des=traj.q_des)
    res = tail.simulate(trajectory, traj.t)
    released = [e for e in res.events if e["reason"] == "tension"]
    assert released, "the bend and return hands segment 1 over between pairs"
    for e in released:
        # the released cable's tie-off tension, extrapolated from the two outputs before the
        # event to its time, is zero to a tenth of one output's change
        s = np.searchsorted(res.t, e["t"]) - 1
        for cable in set(e["from"]) - set(e["to"]):
            T = res.T[:, cable - 1, e["segment"] - 1]
            slope = (T[s] - T[s - 1]) / (res.t[s] - res.t[s - 1])
            assert slope < 0
            assert abs(T[s] + slope * (e["t"] - res.t[s])) < 0.1 * (T[s - 1] - T[s])


def test_the_small_signal_model_refuses_a_tail_with_friction():
    from usrt.capability.cli import linear_summary
    from usrt.capability.small_signal import linearize
    from usrt.errors import InputError

    tail = usrt.Tail(_core.Parameters(mu_cable=MU))
    with pytest.raises(InputError, match=r"mu_cable = 0\.15.*frictionless"):
        linearize(tail)
    # usrt-envelope's summary says why it has no linear model, and goes on without one
    assert "mu_cable = 0.15" in linear_summary(tail, [1.0], [0.0])["error"]
    assert "modes" in linear_summary(usrt.Tail(), [1.0], [0.0])


def test_the_mujoco_export_says_it_leaves_the_friction_out(tmp_path):
    import warnings

    from helpers import run_main
    from usrt.errors import FrictionIgnoredWarning
    from usrt.export.cli import main as export_main
    from usrt.export.mjcf import mjcf

    with pytest.warns(FrictionIgnoredWarning, match="mu_cable = 0.15"):
        text = mjcf(_core.Parameters(mu_cable=MU))
    assert "Cable friction: NOT exported" in text
    with warnings.catch_warnings():
        warnings.simplefilter("error", FrictionIgnoredWarning)
        frictionless = mjcf(_core.Parameters())
    assert "Cable friction" not in frictionless
    # the same model otherwise: only the comment's line differs
    assert [line for line in text.splitlines() if "Cable friction" not in line] == frictionless.splitlines()
    params = tmp_path / "friction.toml"
    params.write_text(f"mu_cable = {MU}\n")
    r = run_main(export_main, "--mjcf", tmp_path / "tail.xml", "--params", params, "--actuators", "none")
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("usrt-export: warning: Cable friction: NOT exported") == 1
    assert os.path.exists(tmp_path / "tail.xml")


def test_the_viewer_panel_shows_what_the_motors_pull():
    from types import SimpleNamespace

    from usrt.viewer.panel import legend_html, sample_text

    traj = read_trajectory(HYSTERESIS, 6, 2)
    traj.t, traj.q_des, traj.lines = traj.t[::50], traj.q_des[::50], traj.lines[::50]
    sol = run(traj, "static", params=_core.Parameters(mu_cable=MU))
    viewed = SimpleNamespace(solution=sol, plant=None, task_error=None, body_wrench=None, peak_tension=lambda: 1.0)
    i = int(np.argmax(np.abs(sol.motor_tensions - sol.T).max(axis=(1, 2))))
    text = sample_text(viewed, i)
    for k in range(sol.T.shape[2]):
        assert f"| segment {k + 1} motor | " + " | ".join(f"{x:.2f}" for x in sol.motor_tensions[i, :, k]) in text
    assert "tie-off tension" in legend_html(viewed)
    frictionless = run(traj, "static")
    assert "motor" not in sample_text(SimpleNamespace(solution=frictionless, plant=None, task_error=None,
                                                      body_wrench=None), i)


def test_the_feedback_s_cable_step_is_the_friction_statics_own():
    """A shape off by 50 and 25 micrometres on two cables, every cable being pulled in: one
    step of the shape feedback, through the statics of the cables sliding at those rates,
    lands the friction statics' tip within a thousandth of its error (what is left is of
    second order); the frictionless sensitivity, off by the friction's first-order terms,
    lands it several times further off."""
    from usrt.control import ActuationModule
    from usrt.control.shape_feedback import ShapeFeedback
    from helpers import sweep_q

    tail = usrt.Tail(_core.Parameters(mu_cable=MU))
    module = ActuationModule().validate()
    _, q = sweep_q()
    fb = ShapeFeedback(tail, module, q[:1], [None], "static", gain=1.0)
    rate = np.full((3, 2), -0.05)  # every cable pulled in at 5 cm/s
    for s in (0, 250, 400):
        reference = tail.solve_static(tail.cable_displacements(q[s]), delta_rate=rate)
        delta = tail.cable_displacements(q[s])
        delta[1, 0] -= 5e-5
        delta[2, 1] += 2.5e-5
        off = tail.solve_static(delta, q0=reference.q, delta_rate=rate)
        assert off.converged and reference.converged
        before = np.linalg.norm(fb.tip(off.q) - fb.tip(reference.q))
        after = {}
        for name, r in (("friction", rate), ("frictionless", None)):
            step = fb.estimator.readings.to_cables(fb.cable_step(off.q, off.T, reference.q, reference.taut, r))
            on = tail.solve_static(delta + step, q0=off.q, T0=off.T, taut=off.taut, delta_rate=rate)
            after[name] = np.linalg.norm(fb.tip(on.q) - fb.tip(reference.q))
        assert before > 2e-4 and after["friction"] < 1e-3 * before, (s, before, after)
        assert after["frictionless"] > 4 * after["friction"], (s, before, after)
