"""usrt.run and usrt.Solution: the API under usrt-run, its files and reading them back."""

import json
import os

import numpy as np
import pytest

import usrt
from helpers import EXAMPLES, sweep_q
from usrt import taut_sets
from usrt.csv_table import read_table, write_table
from usrt.trajectory_file import read_trajectory

SWEEP = os.path.join(EXAMPLES, "sweep.csv")


def test_run_returns_the_engine_s_static_solution():
    """usrt.run on the sweep file is the engine's warm-started static trajectory of the
    same displacements, sample for sample."""
    sol = usrt.run(SWEEP)
    tail = usrt.Tail()
    t, q_des = sweep_q()
    delta_des = np.array([tail.cable_displacements(x) for x in q_des])
    ref = tail.static_trajectory(delta_des)
    assert isinstance(sol, usrt.Solution) and len(sol) == 501 and sol.model == "static"
    np.testing.assert_allclose(sol.t, t, atol=1e-12)
    np.testing.assert_allclose(sol.q, ref.q, atol=1e-9)
    np.testing.assert_allclose(sol.T, ref.T, atol=1e-7)
    assert sol.taut_sets == ref.taut
    assert sol.solved.all() and sol.summary["samples"] == 501
    assert sol.setpoints().position.shape == (501, 6)
    assert "static model, 501 samples" in repr(sol)


def test_taut_sets_are_held_once_and_converted_in_one_place():
    sets = [((1, 2), (2, 3)), ((1, 3), ()), ((1,), (2,)), ((3,), (1, 2, 3))]
    mask = taut_sets.from_engine(sets + [None], 2)
    assert mask.shape == (5, 2, 3) and not mask[4].any()
    assert mask[0, 0].tolist() == [True, True, False] and mask[1, 1].tolist() == [False, False, False]
    assert taut_sets.to_engine(mask, [True] * 4 + [False]) == sets + [None]
    text = taut_sets.to_text(mask, [True, True, True, False, False])
    assert text.tolist() == [["12", "23"], ["13", "0"], ["1", "2"], ["", ""], ["", ""]]
    np.testing.assert_array_equal(taut_sets.from_text(text[:3]), mask[:3])
    assert [taut_sets.set_text(c) for c in ((1, 2), (3,), ())] == ["12", "3", "0"]


def test_a_solution_reads_back_from_its_folder(tmp_path):
    """Solution.write then Solution.read: the same arrays to the digits written, the
    same taut sets, statuses and summary (dynamic model, so velocities too)."""
    sol = usrt.run(SWEEP, model="dynamic")
    written = sol.write(tmp_path / "run", plot=False)
    assert sorted(os.path.basename(p) for p in written) == ["setpoints.csv", "solution.csv", "summary.json"]
    back = usrt.Solution.read(tmp_path / "run")
    assert back.model == "dynamic" and len(back) == len(sol)
    for name in ("t", "q", "v", "T", "delta", "tip"):
        a, b = getattr(sol, name), getattr(back, name)
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-12 * max(1.0, np.nanmax(np.abs(a))), err_msg=name)
    np.testing.assert_array_equal(back.taut, sol.taut)
    np.testing.assert_array_equal(back.status, sol.status)
    assert back.summary == json.loads((tmp_path / "run" / "summary.json").read_text())
    assert back.params.to_dict().keys() == sol.params.to_dict().keys()
    np.testing.assert_allclose(back.params.k_ex, sol.params.k_ex)


def test_the_round_trip_keeps_failed_samples_and_kinematic_runs(tmp_path):
    sol = usrt.run(SWEEP, model="kinematic")
    sol.write(tmp_path / "kin")
    back = usrt.Solution.read(tmp_path / "kin")
    assert not back.has_taut and back.taut_sets == [None] * len(back) and np.isnan(back.T).all()
    np.testing.assert_allclose(back.delta, sol.delta, rtol=1e-9, atol=1e-14)


def test_csv_numbers_have_the_digits_asked_for_and_empty_cells_for_nan(tmp_path):
    path = tmp_path / "x.csv"
    x = np.array([np.pi, np.nan, -np.inf, 1e-300])
    with open(path, "w") as f:
        write_table(f, ["a", "b", "s"], ["m", "N", "-"], [x, 2 * x, np.array(list("wxyz"), dtype=object)], digits=6,
                    comments=["made by the test"])
    text = path.read_text().splitlines()
    assert text[:3] == ["# made by the test", "# units: m,N,-", "a,b,s"]
    assert text[3:] == ["3.14159,6.28319,w", ",,x", ",,y", "1e-300,2e-300,z"]
    comments, units, header, cells = read_table(path)
    assert comments == ["made by the test"] and units == ["m", "N", "-"] and header == ["a", "b", "s"]
    assert cells["a"].tolist() == ["3.14159", "", "", "1e-300"]
    with pytest.raises(ValueError, match="digits"), open(path, "w") as f:
        write_table(f, ["a"], ["m"], [x], digits=0)


def test_numpy_reads_the_solution_csv_skipping_the_comment_lines(tmp_path):
    sol = usrt.run(SWEEP)
    sol.write(tmp_path / "o")
    data = np.loadtxt(tmp_path / "o" / "solution.csv", delimiter=",", comments="#", skiprows=3, usecols=range(29))
    np.testing.assert_allclose(data[:, 7], sol.q[:, 6], rtol=1e-9)


def test_the_progress_covers_reading_solving_and_the_dynamic_model():
    seen = []
    usrt.run(SWEEP, model="dynamic", progress=lambda phase, done, total: seen.append((phase, done, total)))
    phases = [p for p, _, _ in seen]
    assert phases[0] == "read" and seen[0][1:] == (501, 501) and "solve" in phases
    solve = [(d, n) for p, d, n in seen if p == "solve"]
    assert solve[-1] == (501, 501) and len(solve) > 100  # per output time, as the integrator goes
    assert all(b[0] >= a[0] for a, b in zip(solve, solve[1:]))


def test_a_dynamic_start_that_cannot_be_solved_is_a_simulation_error():
    """Every cable hauled in 5 cm: no taut set holds that without a cable pushing, so there
    is no static start. The README promises usrt.SimulationError; the engine raises a
    bare RuntimeError."""
    tail = usrt.Tail()
    t = np.linspace(0.0, 0.1, 11)
    delta = np.full((11, 3, 2), -0.05)
    with pytest.raises(usrt.SimulationError) as e:
        tail.simulate(usrt.Trajectory(t, delta_des=delta), t)
    assert e.value.t == 0.0 and e.value.flag == "initial_state" and "at the start" in str(e.value)


def test_a_run_whose_dynamic_start_fails_reports_every_sample(tmp_path):
    text = "t," + ",".join(f"d{j}_{k}" for k in (1, 2) for j in (1, 2, 3)) + "\n" + \
        "".join(f"{0.01 * s:.2f}" + ",-0.05" * 6 + "\n" for s in range(5))
    (tmp_path / "slack.csv").write_text(text)
    sol = usrt.run(tmp_path / "slack.csv", model="dynamic")
    assert (sol.status == "not_reached").all()
    assert "at the start" in sol.summary["solver"]["failure"]["message"]


def test_parameters_and_tails_pickle():
    import pickle

    p = usrt.Parameters(g=9.5, k_ex=[100.0] * 6)
    back = pickle.loads(pickle.dumps(p))
    assert back.to_dict().keys() == p.to_dict().keys()
    for k, v in p.to_dict().items():
        np.testing.assert_array_equal(np.asarray(getattr(back, k)), np.asarray(v))
    tail = usrt.Tail(p)
    tail.static_options = usrt.StaticOptions(tolerance=1e-9, max_iterations=40)
    t2 = pickle.loads(pickle.dumps(tail))
    assert isinstance(t2, usrt.Tail) and t2.params.g == 9.5 and t2.static_options.max_iterations == 40
    q = np.full(12, 0.1)
    np.testing.assert_array_equal(t2.cable_displacements(q), tail.cable_displacements(q))


def test_a_trajectory_file_can_be_read_once_and_run_with_several_models():
    traj = read_trajectory(SWEEP)
    static, kinematic = usrt.run(traj), usrt.run(traj, model="kinematic")
    np.testing.assert_allclose(kinematic.q, traj.q_des)
    assert static.summary["angle_error_rad"]["max"] > 0 and "angle_error_rad" not in kinematic.summary


def test_a_folder_without_the_run_s_parameters_is_named(tmp_path):
    (tmp_path / "summary.json").write_text('{"model": "static", "samples": 1}')
    with pytest.raises(ValueError, match="summary.json has no parameters"):
        usrt.Solution.read(tmp_path)
