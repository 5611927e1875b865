"""``usrt.run`` and ``usrt-run --base``: the body wrench in every model's solution.csv and
summary, a base-motion file read under the trajectory files' rules, and each bad one
refused (exit 2, file and line named, nothing written)."""

import json
import os

import numpy as np
import pytest

import usrt
from helpers import EXAMPLES, csv_comments, csv_rows, run_main
from usrt.cli import main
from usrt.solution import WRENCH_COLUMNS

SWEEP = os.path.join(EXAMPLES, "sweep.csv")   # 0 to 0.5 s


def base_file(path, t, position, orientation=None, rpy=None):
    columns = ["t", "base_x", "base_y", "base_z"] + (["base_qw", "base_qx", "base_qy", "base_qz"] if rpy is None else
                                                     ["base_roll", "base_pitch", "base_yaw"])
    values = np.column_stack([t, position, orientation if rpy is None else rpy])
    path.write_text(",".join(columns) + "\n" + "\n".join(",".join(f"{x:.17g}" for x in row) for row in values) + "\n")
    return str(path)


def heave_and_roll(t):
    """A trotting body: 1 cm heave and 3 degrees of roll at 2 Hz."""
    position = np.c_[0.01 * np.sin(4 * np.pi * t), 0 * t, 0 * t]
    rpy = np.c_[np.radians(3) * np.sin(4 * np.pi * t + 0.3), 0 * t, 0 * t]
    return position, rpy


def test_every_model_writes_the_body_wrench(tmp_path):
    tail = usrt.Tail()
    for model in ("kinematic", "static", "dynamic"):
        sol = usrt.run(SWEEP, model=model)
        assert np.isfinite(sol.body_wrench).all()
        if model == "kinematic":   # the prescribed motion: q_des and its spline's rates
            q, v, vdot = usrt.Trajectory(sol.t, q_des=sol.q_des).evaluate(sol.t)
            np.testing.assert_allclose(sol.body_wrench, tail.body_wrench(q, v, vdot), rtol=0, atol=1e-12)
            assert np.abs(vdot).max() > 1.0
        elif model == "static":    # the weight and its moment
            np.testing.assert_allclose(sol.body_wrench, tail.body_wrench(sol.q), rtol=0, atol=1e-13)
        folder = tmp_path / model
        sol.write(str(folder))
        rows = csv_rows(folder / "solution.csv")
        header = list(rows[0])
        units = dict(zip(header, csv_comments(folder / "solution.csv")[-1].removeprefix("units: ").split(",")))
        assert [units[c] for c in WRENCH_COLUMNS] == ["N", "N", "N", "N m", "N m", "N m"]
        written = np.array([[float(r[c]) for c in WRENCH_COLUMNS] for r in rows])
        np.testing.assert_allclose(written, sol.body_wrench, rtol=1e-9, atol=1e-12)
        again = usrt.Solution.read(str(folder))
        np.testing.assert_allclose(again.body_wrench, sol.body_wrench, rtol=1e-9, atol=1e-12)
        peaks = json.loads((folder / "summary.json").read_text())["body_wrench"]
        force = np.linalg.norm(sol.body_wrench[:, :3], axis=1)
        moment = np.linalg.norm(sol.body_wrench[:, 3:], axis=1)
        assert peaks["peak_force_N"] == pytest.approx(force.max())
        assert peaks["peak_force_t"] == sol.t[force.argmax()]
        assert peaks["peak_moment_Nm"] == pytest.approx(moment.max())
        assert peaks["peak_moment_t"] == sol.t[moment.argmax()]


def test_a_base_file_in_every_model(tmp_path):
    t = np.linspace(0.0, 0.6, 61)
    position, rpy = heave_and_roll(t)
    path = base_file(tmp_path / "trot.csv", t, position, rpy=rpy)
    motion = usrt.BaseMotion(t, position=position, rpy=rpy)
    tail = usrt.Tail()
    dynamic = usrt.run(SWEEP, model="dynamic", base=path)
    ts = dynamic.t
    direct = tail.simulate(usrt.Trajectory(ts, q_des=dynamic.q_des), ts, base=motion)
    np.testing.assert_allclose(dynamic.body_wrench, direct.body_wrench, rtol=0, atol=1e-12)
    assert np.abs(dynamic.body_wrench - usrt.run(SWEEP, model="dynamic").body_wrench).max() > 0.1
    assert dynamic.summary["base"] == {"file": path, "still": False}
    kinematic = usrt.run(SWEEP, model="kinematic", base=path)
    q, v, vdot = usrt.Trajectory(ts, q_des=kinematic.q_des).evaluate(ts)
    np.testing.assert_allclose(kinematic.body_wrench, tail.body_wrench(q, v, vdot, base=motion, t=ts), atol=1e-12)
    # statics: a still base (tilted), as a file with quaternions
    tilt = usrt.BasePose(rpy=(0.2, -0.1, 0.3)).orientation
    still = base_file(tmp_path / "tilt.csv", t[[0, -1]], np.zeros((2, 3)), orientation=np.tile(tilt, (2, 1)))
    static = usrt.run(SWEEP, model="static", base=still)
    assert static.solved.all()
    g_b = usrt.BasePose(orientation=tilt).rotation.T @ [-9.81, 0, 0]
    coms = tail.kinematics(static.q[250])["coms"]
    np.testing.assert_allclose(static.body_wrench[250, :3], tail.params.mass.sum() * g_b, atol=1e-13)
    np.testing.assert_allclose(static.body_wrench[250, 3:], sum(np.cross(c, m * g_b) for c, m in
                                                                zip(coms, tail.params.mass)), atol=1e-13)
    assert np.abs(static.q - usrt.run(SWEEP, model="static").q).max() > 1e-3   # the tilt moved the shape
    with pytest.raises(usrt.InputError, match="trot.csv: the base moves .* the static model takes a still base"):
        usrt.run(SWEEP, model="static", base=path)


def test_usrt_run_base_end_to_end(tmp_path):
    t = np.linspace(0.0, 0.5, 51)
    position, rpy = heave_and_roll(t)
    path = base_file(tmp_path / "trot.csv", t, position, rpy=rpy)
    out = tmp_path / "out"
    done = run_main(main, "--trajectory", SWEEP, "--model", "dynamic", "--base", path, "--out", out)
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["base"]["file"] == path and "--base" in summary["command_line"]
    assert "Peak force on the body" in done.stdout


def quaternions(t):
    return np.array([usrt.BasePose(rpy=(0.3 * np.sin(x), 0, 0)).orientation for x in t])


@pytest.mark.parametrize(
    "change, words",
    [
        (lambda c: c.__setitem__((3, 4), c[3, 4] * 1.01), "base.csv:5: base_qw..base_qz = ("),
        (lambda c: c.__setitem__((3, slice(4, 8)), -c[3, 4:8]), "base.csv:5: base_qw..base_qz flips sign from line 4"),
        (lambda c: c.__setitem__((2, 0), c[1, 0]), "base.csv:4: t = 0.09999999999999999 does not increase"),
        (lambda c: c.__setitem__((6, 2), np.nan), "base.csv:8: base_y = 'nan' is not finite"),
        (lambda c: c.resize((4, 8), refcheck=False), "base.csv:5: the base motion covers 0 to 0.3 s, shorter than the "
                                                     "trajectory sweep.csv (0 to 0.5 s)"),
    ],
)
def test_bad_base_files_exit_2_naming_the_line(tmp_path, change, words):
    t = np.linspace(0.0, 0.6, 7)
    cells = np.column_stack([t, np.zeros((7, 3)), quaternions(t)])
    change(cells)
    path = tmp_path / "base.csv"
    path.write_text("t,base_x,base_y,base_z,base_qw,base_qx,base_qy,base_qz\n" +
                    "\n".join(",".join(f"{x:.17g}" for x in row) for row in cells) + "\n")
    out = tmp_path / "out"
    done = run_main(main, "--trajectory", SWEEP, "--model", "dynamic", "--base", path, "--out", out)
    assert done.returncode == 2, done.stderr
    assert words in done.stderr, done.stderr
    assert done.stderr.startswith("usrt-run: error: ") and "Traceback" not in done.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    "header, words",
    [
        ("t,base_x,base_y,base_z", "base.csv:1: no orientation columns"),
        ("t,base_x,base_y,base_z,base_roll,base_pitch,base_yaw,base_qw", "not both"),
        ("t,base_x,base_z,base_roll,base_pitch,base_yaw", "base.csv:1: missing position column 'base_y'"),
        ("t,base_x,base_y,base_z,base_roll,base_pitch", "missing orientation column 'base_yaw'"),
        ("t,base_x,base_y,base_z,base_roll,base_pitch,base_yaw,speed", "base.csv:1: unknown column 'speed'"),
    ],
)
def test_bad_base_headers(tmp_path, header, words):
    n = header.count(",") + 1
    path = tmp_path / "base.csv"
    path.write_text(header + "\n" + ",".join(["0"] * n) + "\n" + ",".join(["1"] + ["0"] * (n - 1)) + "\n")
    done = run_main(main, "--trajectory", SWEEP, "--base", path, "--out", tmp_path / "out")
    assert done.returncode == 2 and words in done.stderr, done.stderr


def test_a_turn_too_large_between_rpy_samples(tmp_path):
    t = np.array([0.0, 0.3, 0.6])
    path = base_file(tmp_path / "base.csv", t, np.zeros((3, 3)), rpy=np.c_[[0.0, 2.0, 2.1], [0, 0, 0], [0, 0, 0]])
    done = run_main(main, "--trajectory", SWEEP, "--model", "kinematic", "--base", path, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert "base.csv:3: the orientation turns 114.59" in done.stderr and "at most 90 deg" in done.stderr
