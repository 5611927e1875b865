"""Task-space targets through the command line: usrt-run with tip or direction columns
(solution.csv's task_error, summary.json's task section, the warnings, the refusals), and
usrt-workspace (its points are static shapes, its boundary at the stops, its files)."""

import json
import os

import numpy as np
import pytest

import usrt
from helpers import EXAMPLES, csv_comments, csv_rows, run_main
from usrt.cli import main as usrt_run
from usrt.reachable import bend_angles
from usrt.workspace_cli import main as usrt_workspace

TIP_CIRCLE = os.path.join(EXAMPLES, "tip_circle.csv")
TAIL = usrt.Tail(usrt.Parameters())


def column(rows, name):
    return np.array([float(r[name]) if r[name] else np.nan for r in rows])


def write_csv(path, header, rows):
    path.write_text(",".join(header) + "\n" + "".join(",".join(f"{v:.17g}" for v in r) + "\n" for r in rows))
    return str(path)


def directions_of(q):
    R = TAIL.kinematics(q)["rotations"]
    return np.concatenate([R[d][:, 2] for d in TAIL.params.tie_off])


DIRECTIONS = [f"dir{d}_{x}" for d in (3, 6) for x in "xyz"]


def test_the_tip_circle_is_met_and_its_task_error_written(tmp_path):
    out = tmp_path / "o"
    r = run_main(usrt_run, "--trajectory", TIP_CIRCLE, "--out", out)
    assert r.returncode == 0, r.stderr
    assert "warning" not in r.stderr
    rows = csv_rows(out / "solution.csv")
    header = list(rows[0])
    units = csv_comments(out / "solution.csv")[1][len("units: "):].split(",")
    assert units[header.index("task_error")] == "m"
    target = np.loadtxt(TIP_CIRCLE, delimiter=",", skiprows=2)
    tip = np.stack([column(rows, f"tip_{x}") for x in "xyz"], axis=1)
    np.testing.assert_allclose(tip, target[:, 1:], atol=1e-9)
    np.testing.assert_allclose(column(rows, "task_error"), np.linalg.norm(tip - target[:, 1:], axis=1), atol=1e-9)
    # each row's displacements hold its shape (forward statics from the written cables)
    for s in (0, 250, 500):
        q = np.array([column(rows, c)[s] for c in [f"phi{i}" for i in range(1, 7)] + [f"theta{i}" for i in range(1, 7)]])
        d = np.array([[column(rows, f"d{j}_{k}")[s] for k in (1, 2)] for j in (1, 2, 3)])
        f = TAIL.solve_static(d, q0=q)
        np.testing.assert_allclose(TAIL.kinematics(f.q)["disks"][-1], target[s, 1:], atol=1e-8)
        # the body wrench beside the task columns: on the still, level base, the tail's weight and its moment
        g, m = np.array([-9.81, 0, 0]), TAIL.params.mass
        weight = np.r_[m.sum() * g, sum(np.cross(c, mj * g) for c, mj in zip(TAIL.kinematics(q)["coms"], m))]
        wrench = [column(rows, c)[s] for c in ("Fb_x", "Fb_y", "Fb_z", "Mb_x", "Mb_y", "Mb_z")]
        np.testing.assert_allclose(wrench, weight, rtol=1e-9, atol=1e-12)
    task = json.loads((out / "summary.json").read_text())["task"]
    assert task["kind"] == "tip" and task["unit"] == "m" and task["unreachable_spans"] == []
    assert task["peak_task_error"]["max"] < 1e-9
    assert (out / "setpoints.csv").exists()
    # the viewer shows the column
    from usrt.viewer.viewed_run import read_folder

    run = read_folder(str(out))
    np.testing.assert_allclose(run.task_error, column(rows, "task_error"))
    assert run.task_error_unit == "m"
    assert usrt.Solution.read(str(out)).task_unit == "m"


def test_tips_out_of_reach_are_spans_in_the_summary_and_a_warning(tmp_path):
    near = TAIL.kinematics(TAIL.solve_static(TAIL.cable_displacements(np.full(12, 0.05))).q)["disks"][-1]
    rows = [(0.0, *near), (1.0, 0.0, 0.0, 0.6), (2.0, 0.0, 0.0, 0.61), (3.0, *near)]
    path = write_csv(tmp_path / "far.csv", ["t", "tip_x", "tip_y", "tip_z"], rows)
    r = run_main(usrt_run, "--trajectory", path, "--out", tmp_path / "o")
    assert r.returncode == 0, r.stderr
    assert "out of reach at 2 samples in 1 span(s), first far.csv:3..4" in r.stderr
    task = json.loads((tmp_path / "o" / "summary.json").read_text())["task"]
    (span,) = task["unreachable_spans"]
    assert (span["first_line"], span["last_line"], span["samples"]) == (3, 4, 2)
    out = csv_rows(tmp_path / "o" / "solution.csv")
    assert [x["status"] for x in out] == ["converged", "unreachable", "unreachable", "converged"]
    err = column(out, "task_error")
    # beyond the straight tail's reach (0.475 m from joint 1), at least that far away
    assert err[1] >= 0.6 - 0.475 - 1e-9 and err[2] >= 0.61 - 0.475 - 1e-9
    assert span["max_task_error"] == pytest.approx(err[2]) and task["peak_task_error"]["line"] == 4


def test_directions_are_normalised_within_one_percent_and_refused_beyond(tmp_path):
    shapes = [TAIL.solve_static(TAIL.cable_displacements(q)).q
              for q in (np.r_[np.full(6, 0.05), np.full(6, 0.1)], np.r_[np.full(6, 0.05), np.full(6, 0.12)])]
    z = [directions_of(q) for q in shapes]
    # dir3 the furthest off: the warning names it
    rows = [(0.0, *(z[0] * np.repeat([1.005, 1.002], 3))), (0.1, *z[1])]
    r = run_main(usrt_run, "--trajectory", write_csv(tmp_path / "d.csv", ["t"] + DIRECTIONS, rows),
                 "--out", tmp_path / "o")
    assert r.returncode == 0, r.stderr
    assert "usrt-run: warning: d.csv: direction columns normalised (up to 0.5 % off unit length, dir3 at line 2)" \
        in r.stderr
    out = csv_rows(tmp_path / "o" / "solution.csv")
    q = np.array([[float(x[f"{a}{i}"]) for a in ("phi", "theta") for i in range(1, 7)] for x in out])
    np.testing.assert_allclose(q, shapes, atol=1e-9)
    assert column(out, "task_error").max() < 1e-9
    units = csv_comments(tmp_path / "o" / "solution.csv")[1][len("units: "):].split(",")
    assert units[list(out[0]).index("task_error")] == "rad"
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["task"]["kind"] == "directions" and summary["input_warnings"]

    rows = [(0.0, *z[0]), (0.1, *(z[1] * np.r_[np.ones(3), np.full(3, 1.02)]))]
    r = run_main(usrt_run, "--trajectory", write_csv(tmp_path / "bad.csv", ["t"] + DIRECTIONS, rows),
                 "--out", tmp_path / "o2")
    assert r.returncode == 2
    assert "bad.csv:3: dir6 has length 1.02" in r.stderr and "unit vectors" in r.stderr
    assert not (tmp_path / "o2").exists()


@pytest.mark.parametrize("header, words", [
    (["t", "tip_x", "tip_y"], "missing tip column 'tip_z'"),
    (["t", "tip_x", "tip_y", "tip_z", "d1_1"], "not both cable displacements and a tip target"),
    (["t", "dir3_x", "dir3_y", "dir3_z", "tip_x", "tip_y", "tip_z"], "not both a tip target and direction targets"),
    (["t"] + DIRECTIONS[:5], "missing directions column 'dir6_z'"),
])
def test_task_columns_are_checked(header, words, tmp_path):
    path = write_csv(tmp_path / "x.csv", header, [[0.0] + [0.1] * (len(header) - 1)])
    r = run_main(usrt_run, "--trajectory", path, "--out", tmp_path / "o")
    assert r.returncode == 2 and words in r.stderr, r.stderr


def test_the_kinematic_model_refuses_task_targets(tmp_path):
    r = run_main(usrt_run, "--trajectory", TIP_CIRCLE, "--model", "kinematic", "--out", tmp_path / "o")
    assert r.returncode == 2 and "needs joint-angle columns" in r.stderr


def test_the_dynamic_model_follows_the_solved_displacements(tmp_path):
    tips = np.loadtxt(TIP_CIRCLE, delimiter=",", skiprows=2)[:51]
    path = write_csv(tmp_path / "c.csv", ["t", "tip_x", "tip_y", "tip_z"], tips)
    for model in ("static", "dynamic"):
        r = run_main(usrt_run, "--trajectory", path, "--model", model, "--out", tmp_path / model)
        assert r.returncode == 0, r.stderr
    plan, out = (csv_rows(tmp_path / m / "solution.csv") for m in ("static", "dynamic"))
    assert all(x["status"] == "dynamic" for x in out)
    assert column(out, "task_error")[0] < 1e-9  # it starts from the static answer
    # its tensioned cables keep the static plan's displacements (the dynamic model's constraint,
    # held at the acceleration level with Baumgarte's Kp, Kv: from rest at the start, a
    # transient that settles over ten of its time constants 1 / sqrt(Kp))
    settled = 10 / np.sqrt(TAIL.params.kp)
    for a, b in zip(plan, out):
        for k in (1, 2):
            for j in b[f"pair_{k}"]:
                gap = abs(float(a[f"d{j}_{k}"]) - float(b[f"d{j}_{k}"]))
                assert gap < (1e-6 if float(b["t"]) - tips[0, 0] >= settled else 1e-3)


def test_usrt_workspace_points_are_static_shapes_with_the_boundary_at_the_stops(tmp_path):
    r = run_main(usrt_workspace, "-n", "161", "--json", "--csv", tmp_path / "w.csv", "--plot", tmp_path / "w.png")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["points"] == 161 and summary["rays"] == 20 and summary["boundary_points"] == 20
    assert (tmp_path / "w.png").stat().st_size > 10_000
    rows = csv_rows(tmp_path / "w.csv")
    tip = np.stack([column(rows, f"tip_{x}") for x in "xyz"], axis=1)
    assert np.linalg.norm(tip, axis=1).max() <= 5 * TAIL.params.l_j2j + TAIL.params.l_j2d + 1e-12
    np.testing.assert_allclose(tip.min(axis=0), summary["tip_min_m"])
    p = TAIL.params
    for s in range(0, len(rows), 9):
        d = np.array([[column(rows, f"d{j}_{k}")[s] for k in (1, 2)] for j in (1, 2, 3)])
        q = TAIL.solve_static(d).q if rows[s]["ray"] != "-1" else TAIL.solve_unloaded().q
        np.testing.assert_allclose(TAIL.kinematics(q)["disks"][-1], tip[s], atol=1e-8)
        beta = bend_angles(q, p.n_links)
        assert beta.max() <= p.beta_lim + 1e-9
        if rows[s]["boundary"] == "1":
            assert beta.max() == pytest.approx(p.beta_lim, abs=1e-9)
            assert int(rows[s]["stop_joint"]) == int(np.argmax(beta)) + 1
    text = run_main(usrt_workspace, "-n", "9")
    assert text.returncode == 0 and "9 reachable tip points over 1 rays" in text.stdout


@pytest.mark.parametrize("args, words", [
    (["-n", "0"], "--points 0"),
    (["--points-per-ray", "0"], "--points-per-ray 0"),
    (["--plot", "w.xyz"], "unknown figure format"),
    (["--csv", "no/such/folder/w.csv"], "does not exist"),
])
def test_usrt_workspace_refuses_bad_options(args, words, tmp_path):
    r = run_main(usrt_workspace, *args, cwd=tmp_path)
    assert r.returncode == 2 and words in r.stderr, r.stderr
    assert not list(tmp_path.iterdir())


def test_a_task_target_on_a_tilted_base_is_solved_on_it_and_a_moving_one_refused(tmp_path):
    rpy = (0.4, -0.3, 0.2)
    tilt = usrt.BaseMotion.still(rpy=rpy)
    circle = np.loadtxt(TIP_CIRCLE, delimiter=",", skiprows=2)[:21]
    t, tips = circle[:, 0], circle[:, 1:]
    trajectory = write_csv(tmp_path / "tips.csv", ["t", "tip_x", "tip_y", "tip_z"], circle)
    base = ["t", "base_x", "base_y", "base_z", "base_roll", "base_pitch", "base_yaw"]
    still = write_csv(tmp_path / "tilt.csv", base, [(t[0], 0, 0, 0, *rpy), (t[-1], 0, 0, 0, *rpy)])
    r = run_main(usrt_run, "--trajectory", trajectory, "--base", still, "--out", tmp_path / "static")
    assert r.returncode == 0, r.stderr
    rows = csv_rows(tmp_path / "static" / "solution.csv")
    joints = [f"{a}{i}" for a in ("phi", "theta") for i in range(1, 7)]
    q = np.stack([column(rows, c) for c in joints], axis=1)
    np.testing.assert_allclose(q, TAIL.task_trajectory(tips=tips, base=tilt).q, atol=1e-9)
    assert np.abs(q - TAIL.task_trajectory(tips=tips).q).max() > 1e-3  # the tilt moved the shapes
    assert column(rows, "task_error").max() < 1e-9
    # the body wrench is the weight along gravity in base axes
    g_b = tilt.at(0.0).rotation.T @ [-9.81, 0, 0]
    np.testing.assert_allclose(np.stack([column(rows, f"Fb_{x}") for x in "xyz"], axis=1),
                               np.tile(TAIL.params.mass.sum() * g_b, (len(t), 1)), atol=1e-9)
    moving = write_csv(tmp_path / "roll.csv", base, [(t[0], 0, 0, 0, 0, 0, 0), (t[-1], 0, 0, 0, 0.5, 0, 0)])
    r = run_main(usrt_run, "--trajectory", trajectory, "--base", moving, "--model", "dynamic", "--out", tmp_path / "m")
    assert r.returncode == 2 and "roll.csv: the base moves, and a task-space target is solved by inverse statics" \
        in r.stderr
    assert not (tmp_path / "m").exists()


def test_usrt_workspace_on_a_tilted_base(tmp_path):
    rpy = (20.0, -35.0, 10.0)
    r = run_main(usrt_workspace, "-n", "17", "--json", "--csv", tmp_path / "w.csv", "--base-rpy", *map(str, rpy))
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    np.testing.assert_allclose(summary["base_rpy_deg"], rpy)
    rows = csv_rows(tmp_path / "w.csv")
    tip = np.stack([column(rows, f"tip_{x}") for x in "xyz"], axis=1)
    ws = TAIL.workspace(n=17, base=usrt.BasePose(rpy=np.radians(rpy)))
    np.testing.assert_allclose(tip, ws.tip, atol=1e-9)
    assert np.abs(tip - TAIL.workspace(n=17).tip).max() > 1e-3
    bad = run_main(usrt_workspace, "--base-rpy", "nan", "0", "0", cwd=tmp_path)
    assert bad.returncode == 2 and "--base-rpy" in bad.stderr


def test_a_dynamic_run_of_a_plan_on_one_cable_starts_slack_and_holds_the_plans_taut_set():
    # the tip circle's least-effort plan hangs segment 1 on cable 1 alone throughout; its idle
    # cables commanded exactly to their solved displacements started the DAE on their
    # tension-zero boundary (a pair at zero tension chosen at t = 0, no taut set consistent
    # after the next switch). Commanded as the setpoints pay them out, they start slack.
    plan = usrt.run(TIP_CIRCLE)
    assert plan.taut[:, 0].all(axis=0).tolist() == [True, False, False]
    assert not plan.taut[:, 0, 1:].any()
    run = usrt.run(TIP_CIRCLE, model="dynamic")
    assert run.solved.all() and run.summary["pair_switches"] == []
    assert (run.taut == plan.taut).all()
    margin = run.module.slack_margin
    np.testing.assert_allclose(run.delta_des[:, 0, 0], plan.delta[:, 0, 0], atol=1e-15)
    np.testing.assert_allclose(run.delta_des[:, 1:, 0], plan.delta[:, 1:, 0] + margin, atol=1e-12)
    np.testing.assert_allclose(run.delta_des[:, 0, 1], plan.delta[:, 0, 1] + margin, atol=1e-12)  # the follower
    assert (run.delta[:, 1:, 0] < run.delta_des[:, 1:, 0]).all()  # slack: shorter than paid out
    assert run.task_error[0] < 1e-9  # it starts on the static answer
