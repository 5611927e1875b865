"""Body-moment tracking: a roll-rejection moment (Mz at 1 Hz, inside the envelope) planned on
the dynamic model is reproduced by an independent run -- the cables' commands re-simulated
at tighter tolerances, its moment from the momentum balance written out in the test from
the kinematics -- and tracked through the plant; a yaw moment that leaves the tail swinging
at full speed is tracked and the tail brought to rest after it, the drives stopping without
a fault; a target beyond the envelope is reported with the limits it reaches, not planned
silently."""

import dataclasses
import json
import signal
import types
from pathlib import Path

import numpy as np
import pytest

import usrt
import usrt.control.body_moment
import usrt.control.moment_plan
import usrt.control.streaming
from usrt.body_moment_cli import main as body_moment_main
from usrt.control import ActuationModule, plan_moment
from usrt.control.body_moment import (body_moment, body_moment_setpoints, closed_loop, cycle_samples,
                                      elastic_setpoints, read_body_moment, tracking_error)
from usrt.control.moment_plan import _Motion, rms_norm, segment_angles_to_q
from usrt.errors import BringUpError, ControlError, InputError, Interrupted, SimulationError

from momentum import tail_momentum

STIFFNESS, DAMPING = 2.0e4, 50.0
G = np.array([-9.81, 0.0, 0.0])
PERIOD = 0.004


@pytest.fixture(scope="module")
def tail():
    return usrt.Tail(usrt.Parameters())


@pytest.fixture(scope="module")
def module():
    return ActuationModule().validate()


def roll_target(amplitude, f=1.0, rest_s=0.2, component=2):
    """Mz (or ``component``), ``amplitude`` N m at ``f`` Hz for one period after ``rest_s`` at
    rest, eased in by a quintic smoothstep over it; the other components free (NaN)."""
    t = np.arange(0.0, rest_s + 1.0 / f + 1e-9, PERIOD)
    s = np.clip((t - rest_s) * f, 0, 1)
    target = np.full((len(t), 3), np.nan)
    target[:, component] = amplitude * s ** 3 * (10 - 15 * s + 6 * s * s) * np.sin(2 * np.pi * f * np.maximum(t - rest_s, 0))
    return t, target


def moment_from_momentum(tail, t, q, v):
    """M_b = sum c_j x m_j g - dH_o/dt (docs/model.md section 8), H_o from the kinematics,
    its rate by central differences in time."""
    m = tail.params.mass
    H = np.array([tail_momentum(tail, x, y)[1] for x, y in zip(q, v)])
    weight = np.array([np.cross(tail.kinematics(x)["coms"], m[:, None] * G).sum(axis=0) for x in q])
    return weight - np.gradient(H, t, axis=0)


@pytest.fixture(scope="module")
def feasible(tail, module):
    t, target = roll_target(0.3)
    return t, target, body_moment_setpoints(tail, module, t, target, STIFFNESS, components=(2,), damping=DAMPING,
                                            max_iterations=8)


def test_a_feasible_target_is_reproduced_by_an_independent_run(tail, feasible):
    t, target, tracking = feasible
    plan = tracking.plan
    assert plan.components == (2,) and not plan.binding, [str(b) for b in plan.binding]
    assert plan.relative_error < 0.03, plan.status
    # the planned cables (not the planner's joint-angle trajectory) at 100x tighter tolerances
    res = tail.simulate(usrt.Trajectory(plan.t, delta_des=plan.delta), plan.t,
                        options=usrt.SimulationOptions(rtol=1e-8, atol=1e-10))
    again = moment_from_momentum(tail, plan.t, np.asarray(res.q), np.asarray(res.v))
    inner = slice(2, len(t))  # the start's one-sided differences; the settle window after the target has none
    assert plan.t[len(t) - 1] == plan.target_end == t[-1] and np.isnan(plan.target[len(t):]).all()
    error = rms_norm(again[inner, 2:] - target[inner, 2:]) / rms_norm(target[inner, 2:])
    assert error < 0.05, error
    # the plan stays at rest until the target moves: the weight's moment of its start
    start = plan.t < 0.1
    np.testing.assert_allclose(again[2:np.count_nonzero(start), 2], 0.0, atol=0.02 * np.abs(target[:, 2]).max())


def test_the_elastic_model_and_the_closed_loop_track_it(tail, module, feasible):
    t, target, tracking = feasible
    assert tracking.model_error < 0.10
    loop = closed_loop(tail, module, tracking, STIFFNESS, DAMPING, channel="usrt-test-body-moment")
    assert loop.fault is None, loop.fault
    assert loop.relative_error < 0.10, loop.relative_error
    # the run's figure against the plant's moment from the momentum balance of its own state
    # (over the target's span and a margin, interior differences)
    near = np.flatnonzero((loop.t >= t[0] - 0.02) & (loop.t <= t[-1] + 0.02))
    M = moment_from_momentum(tail, loop.t[near], loop.q[near], loop.v[near])[2:-2]
    error, _ = tracking_error(t, target, loop.t[near][2:-2], M, (2,))
    assert error == pytest.approx(loop.rms_error, rel=0.05)


def test_a_target_that_ends_mid_swing_is_tracked_and_the_tail_brought_to_rest(tail, module):
    # 1.0 N m of yaw at 1 Hz: the shortest profile whose stream ended in a following-error
    # fault when the plan ended with the target (the drives holding a tail at full speed)
    t, target = roll_target(1.0, component=0)
    tracking = body_moment_setpoints(tail, module, t, target, STIFFNESS, components=(0,), damping=DAMPING,
                                     max_iterations=12)
    plan = tracking.plan
    n = len(t)
    # mid-swing: the momentum balance about the up axis (the weight has no moment about it)
    # leaves the tail with H_x = -integral of Mx at the target's end, and the plan carries it
    H_end = tail_momentum(tail, plan.q[n - 1], plan.v[n - 1])[1][0]
    assert abs(np.trapezoid(target[:, 0], t)) > 0.05
    assert H_end == pytest.approx(-np.trapezoid(plan.moment[:n, 0], t), rel=0.05)
    assert np.abs(plan.v[n - 1]).max() > 1.0  # rad/s
    # the commands come to the rest bend, at rest, within the settle window and the motors' limits
    assert plan.t[-1] - plan.target_end == pytest.approx(1.0, abs=PERIOD)
    assert not plan.binding, [str(b) for b in plan.binding]
    rest = np.radians([8.0, 8.0, 0.0, 0.0])
    np.testing.assert_allclose(plan.angles[-1], rest, atol=1e-12)
    rate = np.gradient(plan.angles, plan.t, axis=0)
    assert np.abs(rate[-3:]).max() < 1e-9 and np.abs(np.gradient(rate, plan.t, axis=0)[-3:]).max() < 1e-6
    assert np.abs(tracking.setpoints.velocity[-1]).max() < 0.5  # rad/s at the motors, of up to 600
    loop = closed_loop(tail, module, tracking, STIFFNESS, DAMPING, channel="usrt-test-body-moment-yaw")
    assert loop.fault is None, loop.fault_text()
    assert loop.t[-1] >= plan.t[-1] - PERIOD and loop.t[0] < plan.t[0]  # the approach, the stream, its end
    assert np.abs(loop.v[-1]).max() < 0.01  # rad/s: the plant's joints at rest when the drives are disabled
    assert loop.relative_error < 0.10, loop.relative_error
    # the figure is over the target's span: the plant's moment there against the target, by hand
    inside = (loop.t >= t[0]) & (loop.t <= t[-1] + 1e-9)
    error = rms_norm(loop.moment[inside, :1] - np.interp(loop.t[inside], t, target[:, 0])[:, None])
    assert error == pytest.approx(loop.rms_error, rel=1e-9)


def test_an_infeasible_target_is_flagged_not_clipped(tail, module):
    # 3 N m of roll at 1 Hz: beyond the envelope's 1.7-2.4 N m of oscillating moment there
    t, target = roll_target(3.0)
    plan = plan_moment(tail, t, target, (2,), module=module, max_iterations=8)
    assert plan.relative_error > 0.2
    assert not plan.feasible()
    assert {b.kind for b in plan.binding} & {"stop", "bound"}, [str(b) for b in plan.binding]
    # the moment reported is the dynamic model's of what is commanded, not the target clipped
    res = tail.simulate(usrt.Trajectory(plan.t, q_des=plan.q_des), plan.t)
    np.testing.assert_allclose(plan.moment, res.body_wrench[:, 3:], atol=1e-6)


def test_the_body_moment_is_the_momentum_balance(tail):
    t = np.arange(0.0, 1.0 + 1e-9, PERIOD)
    w = 2 * np.pi
    angles = np.radians([8.0, 8.0, 0.0, 0.0]) + np.outer(0.5 * (1 - np.cos(w * t)), np.radians([3.0, -2.0, 6.0, 5.0]))
    rates = np.outer(0.5 * w * np.sin(w * t), np.radians([3.0, -2.0, 6.0, 5.0]))
    q, v = segment_angles_to_q(tail, angles), segment_angles_to_q(tail, rates)
    M = moment_from_momentum(tail, t, q, v)
    inner = slice(2, -2)
    np.testing.assert_allclose(body_moment(tail, t, q)[inner], M[inner], atol=2e-3 * np.abs(M).max())


def test_a_target_file_is_read_and_its_faults_named(tmp_path):
    path = tmp_path / "target.csv"
    path.write_text("# units: s,N m,N m\nt,Mx,Mz\n0,0,1\n0.1,0,1.1\n0.2,0,1.2\n0.3,0,1.1\n")
    t, M, components = read_body_moment(path)
    assert t.tolist() == [0, 0.1, 0.2, 0.3] and M[:, 2].tolist() == [1, 1.1, 1.2, 1.1] and components == (0, 2)
    assert np.isnan(M[:, 1]).all()
    path.write_text("t,Mb_x,Mb_y,Mb_z\n0,0,1,0\n0.1,0,1.1,0\n0.2,0,1.2,0\n0.3,0,1.1,0\n")
    assert read_body_moment(path)[2] == (0, 1, 2)
    for text, message in (
            ("t,Fx\n0,1\n", "no moment column"),
            ("t,Mx,Mq\n0,0,1\n", "column Mq"),
            ("t,Mx,Mb_x\n0,0,1\n", "both Mx and Mb_x"),
            ("# units: s,N\nt,Mx\n0,0\n0.1,0\n0.2,0\n0.3,0\n", "column Mx in 'N'"),
            ("# units: s\nt,Mx\n0,0\n0.1,0\n0.2,0\n0.3,0\n", "1 units for 2 columns"),
            ("t,Mx\n0,0\n0.1,\n0.2,1\n0.3,0\n", "row 2: Mx is empty"),
            ("t,Mx\n0,0\n0.1,x\n0.2,1\n0.3,0\n", "column Mx, row 2: 'x' is not a number"),
            ("t,Mx\n0,0\n0.2,0\n0.1,1\n0.3,0\n", "row 3: t = 0.1 does not increase"),
            ("t,Mx\n0,0\n0.1,0\n", "2 rows"),
            ("t,Mz,Mz\n0,0,1\n0.1,0,1\n0.2,0,1\n0.3,0,1\n", "column Mz appears twice"),
            ("t,Mx,Mz\n0,0,0\n0.1,0,0\n0.2,0,0\n0.3,0,0\n", "Mx, Mz: zero in every row")):
        path.write_text(text)
        with pytest.raises(InputError, match=message):
            read_body_moment(path)


@pytest.mark.parametrize("text, argv, message", [
    ("t,Mx\n0,0\n0.1,0\n0.2,1\n0.3,x\n", [], "column Mx, row 4"),
    ("t,My\n0,0\n0.1,0\n0.2,0\n0.1,0\n", [], "row 4: t = 0.1"),
    ("t,Mx\n0,0\n0.004,0\n0.008,1\n0.010,0\n", [], "under four cycles"),
    ("t,Mx\n0,0\n0.1,0\n0.2,0\n0.3,0\n", [], "m.csv: Mx: zero in every row"),
    ("t,Mx\n0,0\n0.1,0\n0.2,1\n0.3,0\n", ["--cable-damping", "-1"],
     "--cable-damping -1.0: must be a finite number >= 0"),
    ("t,Mx\n0,0\n0.1,0\n0.2,1\n0.3,0\n", ["--knot-s", "0"], "--knot-s 0.0"),
    ("t,Mx\n0,0\n0.1,0\n0.2,1\n0.3,0\n", ["--tolerance", "nan"], "--tolerance nan"),
    ("t,Mx\n0,0\n0.1,0\n0.2,1\n0.3,0\n", ["--iterations", "0"], "--iterations 0"),
    ("t,Mx\n0,0\n0.1,0\n0.2,1\n0.3,0\n", ["--settle-s", "0.1"], "--settle-s 0.1: the settle window must span"),
    ("t,Mx\n0,0\n0.1,0\n0.2,1\n0.3,0\n", ["--settle-s", "inf"], "--settle-s inf"),
])
def test_the_cli_refuses_bad_input_and_writes_nothing(tmp_path, capsys, text, argv, message):
    path = tmp_path / "m.csv"
    path.write_text(text)
    out = tmp_path / "out"
    assert body_moment_main([str(path), "--out", str(out), "--quiet"] + argv) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_the_cli_plans_and_flags_an_infeasible_target(tmp_path, capsys):
    t, target = roll_target(3.0, f=2.0, rest_s=0.1)
    path = tmp_path / "roll.csv"
    path.write_text("t,Mz\n" + "".join(f"{a:g},{b:.6f}\n" for a, b in zip(t[::5], target[::5, 2])))
    out = tmp_path / "out"
    assert body_moment_main([str(path), "--out", str(out), "--quiet", "--iterations", "2"]) == 1
    assert "not tracked" in capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert not summary["tracked"] and summary["plan"]["relative_error"] > 0.1 and summary["reasons"]
    header = (out / "moment.csv").read_text().splitlines()[1].split(",")
    assert header[:3] == ["t", "Mz_target", "Mx_plan"]
    assert (out / "trajectory.csv").exists()
    # the planned trajectory is a trajectory file usrt.run reads
    assert usrt.run(str(out / "trajectory.csv"), model="kinematic").solved.all()


def test_the_cli_tracks_a_feasible_target_in_the_closed_loop(tmp_path, capsys):
    t, target = roll_target(0.3)
    path = tmp_path / "roll.csv"
    path.write_text("# units: s,N m\nt,Mz\n" + "".join(f"{a:g},{b:.6f}\n" for a, b in zip(t, target[:, 2])))
    out = tmp_path / "out"
    argv = [str(path), "--out", str(out), "--sim", "--iterations", "8"]
    assert body_moment_main(argv) == 0, capsys.readouterr().err
    assert "  tracked" in capsys.readouterr().out.splitlines()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["tracked"] and summary["components"] == ["Mz"]
    assert summary["closed_loop"]["relative_error"] < 0.10 and summary["closed_loop"]["fault"] is None
    # the file's figures are its columns': the plant's Mz against the target over the rows
    _, _, header, cells = usrt.csv_table.read_table(out / "moment.csv")
    got, want = (usrt.csv_table.numbers(cells[name]) for name in ("Mz_plant", "Mz_target"))
    inside = np.isfinite(want)  # the target's rows; the settle window's after them have none
    assert inside.sum() == len(t) and not inside[len(t):].any() and np.isfinite(got).all()
    assert np.sqrt(np.mean((got - want)[inside] ** 2)) / np.sqrt(np.mean(want[inside] ** 2)) < 0.10
    assert summary["target_span_s"] == [0.0, pytest.approx(t[-1])]
    assert summary["closed_loop"]["final_joint_speed_rad_s"] < 0.01
    assert {"trajectory.csv", "setpoints.csv", "plant.csv"} <= {p.name for p in out.iterdir()}
    # the folder is replaced whole by the next run into it: the closed loop's files go with it
    assert body_moment_main(argv[:-3] + ["--iterations", "1", "--quiet"]) in (0, 1)
    assert (out / "summary.json").exists() and not (out / "plant.csv").exists()
    assert "closed_loop" not in json.loads((out / "summary.json").read_text())


def test_the_cli_names_a_missing_file(tmp_path, capsys):
    assert body_moment_main([str(tmp_path / "none.csv"), "--out", str(tmp_path / "out")]) == 2
    assert "none.csv: no such file" in capsys.readouterr().err


def small_target():
    """0.3 s of Mz, planned with two free coefficients a channel: the cheapest plan there is."""
    t = np.arange(0.0, 0.3 + 1e-9, PERIOD)
    target = np.full((len(t), 3), np.nan)
    target[:, 2] = 0.1 * np.sin(2 * np.pi * t / 0.3)
    return t, target


SMALL = dict(knot_s=0.1, settle_s=0.2)


class CountedTail:
    """The tail, its ``simulate`` calls counted: those numbered in ``fail`` raise, the others
    return the first's result (a cheap stand-in: the runs' results are not what is tested)."""

    def __init__(self, tail, fail=()):
        self.tail, self.fail, self.calls, self.first = tail, set(fail), 0, None

    def __getattr__(self, name):
        return getattr(self.tail, name)

    def simulate(self, *args, **kw):
        self.calls += 1
        if self.calls in self.fail:
            raise SimulationError("refused by the test")
        if self.first is None:
            self.first = self.tail.simulate(*args, **kw)
        return self.first


def test_a_stalled_fit_is_not_converged(tail):
    # every run after the rest bend's fails: no step is taken, the damping grows until it gives up
    t, target = small_target()
    plan = plan_moment(CountedTail(tail, range(2, 1000)), t, target, (2,), max_iterations=15, **SMALL)
    assert not plan.converged and plan.status.startswith("stalled"), plan.status
    assert "8 of 8 Jacobian columns left zero" in plan.status, plan.status


def test_failed_difference_runs_are_retried_then_counted(tail):
    t, target = small_target()
    # call 1 is the rest bend's; 2 the first column group's run, 3 its retry the other way
    assert "left zero" not in plan_moment(CountedTail(tail, {2}), t, target, (2,), max_iterations=1, **SMALL).status
    plan = plan_moment(CountedTail(tail, {2, 3}), t, target, (2,), max_iterations=1, **SMALL)
    assert "1 of 8 Jacobian columns left zero" in plan.status, plan.status


def test_the_costs_jacobian_is_each_coefficients_own(tail):
    t = np.arange(0.0, 0.8 + 1e-9, PERIOD)
    rest = np.radians([8.0, 8.0, 0.0, 0.0])
    motion = _Motion(tail, t, 0.1, rest)
    z = np.random.default_rng(1).normal(0.1, 0.05, motion.n_free * motion.channels)
    costs = lambda z: motion.costs(motion.coefficients(z), rest, 1e-3, 1e-3)  # noqa: E731
    h = 1e-3
    J = np.stack([(costs(z + h * e) - costs(z)) / h for e in np.eye(len(z))], axis=1)  # one column at a time
    np.testing.assert_allclose(motion.costs_jacobian(1e-3, 1e-3), J, atol=1e-9 * np.abs(J).max())


def test_a_zero_target_or_an_empty_span_is_refused(tail):
    t, target = small_target()
    target[:, 2] = 0.0
    with pytest.raises(InputError, match="zero in every named component"):
        plan_moment(tail, t, target, (2,))
    with pytest.raises(InputError, match="zero in every named component"):
        tracking_error(t, target, t, target, (2,))
    with pytest.raises(InputError, match="no sample in the target's span"):
        tracking_error(t, np.ones((len(t), 3)), t + 1.0, np.ones((len(t), 3)))


class UnreachedStream:
    """A StreamRun whose stream was never reached, with ``fault`` (None: none)."""
    fault = None

    def __init__(self, module, setpoints, bus, **kw):
        t = np.arange(3) * PERIOD
        self.plant = types.SimpleNamespace(t=t, q=np.zeros((3, 12)), v=np.zeros((3, 12)))

    def run(self, **kw):
        return types.SimpleNamespace(fault=self.fault)

    def stream_reached(self):
        return None

    def close(self):
        pass


def test_a_stream_never_reached_has_no_time_base(tail, module, monkeypatch):
    t, target = small_target()
    plan = types.SimpleNamespace(t=t, target_end=t[-1])
    tracking = types.SimpleNamespace(setpoints="streamed by the stand-in", plan=plan)
    monkeypatch.setattr(usrt.control.streaming, "StreamRun", UnreachedStream)
    with pytest.raises(ControlError, match="not reached"):
        closed_loop(tail, module, tracking, STIFFNESS)
    monkeypatch.setattr(UnreachedStream, "fault", "a fault in the bring-up")
    loop = closed_loop(tail, module, tracking, STIFFNESS)
    assert np.isnan(loop.t).all() and np.isnan(loop.rms_error) and np.isnan(loop.relative_error)


@pytest.fixture()
def small_file(tmp_path):
    t, target = small_target()
    path = tmp_path / "small.csv"
    path.write_text("t,Mz\n" + "".join(f"{a:g},{b:.6f}\n" for a, b in zip(t, target[:, 2])))
    return [str(path), "--out", str(tmp_path / "out"), "--iterations", "1", "--knot-s", "0.1", "--settle-s", "0.2"]


def motor_speeds(module, t, cables):
    """(N, motors) rad/s at the shafts of cable commands (N, 3, n_segments): each cable's
    rate through its spool and gearbox."""
    return np.stack([np.abs(np.gradient(cables[:, m.cable - 1, m.segment - 1], t)) * m.gear_ratio / m.spool_radius
                     for m in module.motors], axis=1)


def test_a_limit_only_the_elastic_commands_reach_is_reported_with_the_plans(tail, module, small_file, tmp_path,
                                                                           capsys):
    # the CLI's plan of the small target, made here as the CLI makes it (the file read back)
    t, target, components = read_body_moment(small_file[0])
    cycles, wanted = cycle_samples(module, t, target)
    plan = plan_moment(tail, cycles, wanted, components, module=module, max_iterations=1, **SMALL)
    # the slack margins and the stretch add to the plan's cables: the streamed commands turn faster.
    # A speed limit between the two fastest is one only the elastic commands reach.
    commands = elastic_setpoints(tail, module, plan, STIFFNESS, DAMPING).model.u
    planned, streamed = motor_speeds(module, plan.t, plan.delta), motor_speeds(module, plan.t, commands)
    assert streamed.max() > 1.005 * planned.max()
    limit = float(np.sqrt(planned.max() * streamed.max()))
    module_file = tmp_path / "module.toml"
    module_file.write_text(f"[defaults]\nvelocity_limit = {limit!r}\n")

    assert body_moment_main(small_file + ["--module", str(module_file)]) == 1
    captured = capsys.readouterr()
    out = Path(small_file[small_file.index("--out") + 1])
    summary = json.loads((out / "summary.json").read_text())
    reached = summary["plan"]["limits_reached"]
    # every motor over the limit, with the span and the fraction of its own samples there, by hand
    expected = []
    for i, m in enumerate(module.motors):
        over = np.flatnonzero(streamed[:, i] >= limit)
        if over.size:
            expected.append(("speed", m.name, plan.t[over[0]], plan.t[over[-1]], streamed[:, i].max() / limit))
    assert expected
    assert [b["source"] for b in reached] == ["elastic commands"] * len(expected)
    assert [(b["kind"], b["where"]) for b in reached] == [e[:2] for e in expected]
    for b, (_, _, t_from, t_to, fraction) in zip(reached, expected):
        assert (b["t_from"], b["t_to"]) == (pytest.approx(t_from, abs=1e-12), pytest.approx(t_to, abs=1e-12))
        assert b["fraction"] == pytest.approx(fraction, rel=1e-9)
    assert not summary["tracked"] and "setpoint_limit" not in summary
    assert any(r.startswith("the elastic-cable commands reach a limit: speed at") for r in summary["reasons"])
    assert "limit reached: speed at" in captured.out and "in the elastic commands" in captured.out
    assert not (out / "setpoints.csv").exists()


def test_a_nan_error_is_not_tracked(small_file, capsys, monkeypatch):
    real = usrt.control.moment_plan.plan_moment

    def nan_moment(*args, **kw):
        plan = real(*args, **kw)
        return dataclasses.replace(plan, moment=np.full_like(plan.moment, np.nan))
    monkeypatch.setattr(usrt.control.moment_plan, "plan_moment",
                        nan_moment)
    assert body_moment_main(small_file + ["--quiet"]) == 1
    assert "not tracked: the plan's error is nan %" in capsys.readouterr().err


def test_a_closed_loop_that_fails_on_the_bus_is_one_line(small_file, capsys, monkeypatch):
    def fail(*a, **kw):
        raise BringUpError("node 1 did not come up", node=1)
    monkeypatch.setattr(usrt.control.body_moment, "closed_loop", fail)
    assert body_moment_main(small_file + ["--quiet", "--sim"]) == 1
    err = capsys.readouterr().err
    assert err.splitlines() == ["usrt-body-moment: the closed loop failed, nothing written: node 1 did not come up"]
    assert not (Path(small_file[2])).exists()


def test_a_signal_in_the_closed_loop_ends_the_command_as_the_signal(small_file, capsys, monkeypatch):
    """SIGINT while the closed loop streams: the stream stops the drives (Interrupted); the
    command exits 130, as every usrt command stopped by SIGINT does, with nothing written."""
    def interrupted(*a, **kw):
        raise Interrupted("SIGINT", signal=signal.SIGINT, cycle=12, t=0.048, phase="stream")
    monkeypatch.setattr(usrt.control.body_moment, "closed_loop", interrupted)
    assert body_moment_main(small_file + ["--quiet", "--sim"]) == 130
    err = capsys.readouterr().err
    assert err.splitlines() == ["usrt-body-moment: SIGINT: interrupted by SIGINT at cycle 12 (t = 0.0480 s, stream): "
                                "every drive stopped and disabled; nothing written"]
    assert not (Path(small_file[2])).exists()
