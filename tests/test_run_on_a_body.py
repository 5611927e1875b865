"""``usrt-run --body``: the tail on a floating body in flight from the command line. The body's
pose and twist in solution.csv conserve the system's momenta (gravity off: the linear and
the angular about the centre of mass, from the file's columns and the kinematics alone),
summary.json and the figure say what the body did, and each bad body file or option is
refused (exit 2, the key named, nothing written)."""

import json
import os

import numpy as np
import pytest

import usrt
from helpers import csv_comments, csv_rows, run_main
from momentum import system
from usrt.cli import main
from usrt.solution import BODY_COLUMNS
from usrt.trajectory_file import joint_columns

MASS, INERTIA, COM = 4.0, [0.0173, 0.0581, 0.0453], [0.01, 0.0, -0.25]
BODY_TOML = f"""mass = {MASS}
inertia = {INERTIA}
com = {COM}

[initial]
rpy_deg = [30.0, -10.0, 5.0]
position = [0.1, 0.0, 0.2]
velocity = [1.0, 0.5, -2.0]
angular_velocity = [0.3, -0.8, 2.0]
"""


def swing_file(path, t_end=0.3, steps=151, sweep_deg=60.0):
    """Every joint bent 25 degrees, its direction swung sweep_deg (a quintic in time)."""
    t = np.linspace(0.0, t_end, steps)
    s = t / t_end
    psi = np.radians(sweep_deg) * s ** 3 * (10 - 15 * s + 6 * s ** 2)
    q = np.c_[np.tile(np.radians(25) * np.cos(psi)[:, None], 6), np.tile(np.radians(25) * np.sin(psi)[:, None], 6)]
    path.write_text(",".join(["t"] + joint_columns(6)) + "\n" +
                    "\n".join(",".join(f"{x:.17g}" for x in row) for row in np.c_[t, q]) + "\n")
    return str(path)


@pytest.fixture
def files(tmp_path):
    (tmp_path / "body.toml").write_text(BODY_TOML)
    (tmp_path / "no_gravity.toml").write_text("g = 0.0\n")
    return tmp_path, swing_file(tmp_path / "swing.csv")


def test_the_body_in_solution_csv_conserves_the_momenta(files):
    tmp, swing = files
    out = tmp / "out"
    done = run_main(main, "--trajectory", swing, "--model", "dynamic", "--body", tmp / "body.toml", "--params",
                    tmp / "no_gravity.toml", "--rtol", "1e-9", "--atol", "1e-11", "--digits", "17", "--out", out)
    assert done.returncode == 0, done.stderr
    assert "Floating body: roll 30.0 ->" in done.stdout
    rows = csv_rows(out / "solution.csv")
    column = lambda c: np.array([float(r[c]) for r in rows])
    block = lambda names: np.stack([column(c) for c in names], axis=1)
    joints = joint_columns(6)
    q, v = block(joints), block(["d" + c for c in joints])
    pose = {key: block(columns) for key, (columns, _, _) in BODY_COLUMNS.items()}
    t = column("t")

    # the run line and the units row, as every column's
    comments = csv_comments(out / "solution.csv")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["run_id"] in comments[0]
    units = dict(zip(rows[0], comments[-1].removeprefix("units: ").split(",")))
    assert [units[c] for c in BODY_COLUMNS["position"][0]] == ["m"] * 3
    assert [units[c] for c in BODY_COLUMNS["velocity"][0]] == ["m/s"] * 3
    assert [units[c] for c in BODY_COLUMNS["angular_velocity"][0]] == ["rad/s"] * 3

    # the body file's start, and the momenta of body + tail from the columns alone
    start = usrt.BodyState(rpy=np.radians([30.0, -10.0, 5.0]))
    np.testing.assert_allclose(pose["orientation"][0], start.orientation, atol=1e-15)
    np.testing.assert_allclose(pose["position"][0], [0.1, 0.0, 0.2], atol=1e-15)
    np.testing.assert_allclose(pose["velocity"][0], [1.0, 0.5, -2.0], atol=1e-15)
    np.testing.assert_allclose(pose["angular_velocity"][0], [0.3, -0.8, 2.0], atol=1e-15)
    tail = usrt.Tail(usrt.Parameters(g=0.0))
    body = usrt.Body(MASS, INERTIA, com=COM)
    totals = [system(tail, body, *row) for row in zip(q, v, pose["orientation"], pose["velocity"],
                                                        pose["angular_velocity"])]
    M = totals[0][0]
    P = np.array([x[2] for x in totals])
    H = np.array([x[3] for x in totals])
    assert np.abs(P - P[0]).max() < 1e-8 * np.abs(P[0]).max()   # (2e-9 measured at rtol 1e-9)
    assert np.abs(H - H[0]).max() < 3e-7 * np.abs(H[0]).max()   # (5e-8)
    # the centre of mass coasts on its line
    com = np.array([x[1] for x in totals]) + pose["position"]
    np.testing.assert_allclose(com, com[0] + P[0] / M * t[:, None], atol=1e-8)
    # while the swing did turn the body against a coast at its first twist
    assert np.abs(pose["angular_velocity"] - pose["angular_velocity"][0]).max() > 0.3
    assert np.abs(q[-1] - q[0]).max() > 0.2

    # summary.json: the body, its start and end as the file's quaternions say
    s = summary["body"]
    assert s["mass_kg"] == MASS and s["com_m"] == COM
    np.testing.assert_allclose(np.diag(s["inertia_kgm2"]), INERTIA)
    for name, k in (("start", 0), ("end", -1)):
        R = usrt.BasePose(orientation=pose["orientation"][k]).rotation
        assert s[name]["t"] == pytest.approx(t[k])
        assert s[name]["tilt_rad"] == pytest.approx(np.arccos(R[0, 0]), abs=1e-12)
        np.testing.assert_allclose(usrt.BasePose(rpy=s[name]["rpy_rad"]).rotation, R, atol=1e-12)
    speed = np.linalg.norm(pose["angular_velocity"], axis=1)
    assert s["peak_angular_speed_rad_s"] == pytest.approx(speed.max())
    assert s["peak_angular_speed_t"] == pytest.approx(t[speed.argmax()])


def test_the_body_reads_back_and_draws(files):
    tmp, _ = files
    swing = swing_file(tmp / "short.csv", t_end=0.05, steps=26, sweep_deg=5.0)
    out = tmp / "out"
    done = run_main(main, "--trajectory", swing, "--model", "dynamic", "--body", tmp / "body.toml", "--out", out,
                    "--quiet")
    assert done.returncode == 0, done.stderr
    again = usrt.Solution.read(str(out))
    direct = usrt.run(swing, model="dynamic", body=str(tmp / "body.toml"))
    for key in BODY_COLUMNS:
        np.testing.assert_allclose(again.body[key], direct.body[key], rtol=1e-9, atol=1e-12)
    assert usrt.run(swing, model="dynamic").body is None
    pytest.importorskip("matplotlib", reason="the figure draws with matplotlib (the plot extra)")
    from usrt import plots

    figure = plots.floating_body(str(tmp / "body.png"), again, "short swing")
    assert os.path.getsize(figure) > 10_000


MISSING_MASS = BODY_TOML.replace(f"mass = {MASS}\n", "")


@pytest.mark.parametrize("text, words", [
    (MISSING_MASS, "missing 'mass'"),
    (BODY_TOML.replace(f"mass = {MASS}", "mass = -1.0"), "mass = -1.0: must be > 0"),
    (BODY_TOML.replace(f"mass = {MASS}", "mass = true"), "mass: expected a number"),
    (BODY_TOML.replace(f"inertia = {INERTIA}", "inertia = [[1.0, 0.0, 0.0], [0.0, -0.5, 0.0], [0.0, 0.0, 1.0]]"),
     "inertia: not positive definite"),
    (BODY_TOML.replace(f"inertia = {INERTIA}", "inertia = [[1.0, 0.2, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]"),
     "inertia: not symmetric"),
    (BODY_TOML.replace(f"inertia = {INERTIA}", "inertia = [0.1, 0.0, 0.1]"), "inertia: the principal moments"),
    (BODY_TOML.replace(f"inertia = {INERTIA}", "inertia = [0.01, 0.01, 1.0]"), "triangle inequality"),
    (BODY_TOML.replace(f"inertia = {INERTIA}", "inertia = [0.01, 0.01]"), "inertia: expected the 3 principal moments or a 3 x 3"),
    (BODY_TOML.replace(f"com = {COM}", "com = [0.0, 0.0, nan]"), "com = [0.0, 0.0, nan] is not finite"),
    (BODY_TOML.replace("rpy_deg = [30.0, -10.0, 5.0]", "orientation = [1.0, 0.1, 0.0, 0.0]"),
     "initial.orientation = [1.0, 0.1, 0.0, 0.0] has |q| = 1.00498756, not a unit quaternion"),
    (BODY_TOML.replace("rpy_deg = [30.0, -10.0, 5.0]", "rpy_deg = [30.0, -10.0, 5.0]\nrpy = [0.5, 0.0, 0.0]"),
     "give one of orientation, rpy, rpy_deg, not rpy and rpy_deg"),
    (BODY_TOML.replace("mass =", "mas = 1.0\nmass ="), "unknown key 'mas' (expected mass, inertia, com, initial); "
     "did you mean 'mass'?"),
    (BODY_TOML.replace("velocity = [1.0", "omega = [1.0, 0.0, 0.0]\nvelocity = [1.0"), "unknown key 'initial.omega'"),
    (f"mass = 1.0\ninertia = {INERTIA}\ninitial = 3\n", "initial: expected a table"),
    ("mass = [", "body.toml: "),
])
def test_a_bad_body_file_exits_2_naming_the_key(files, text, words):
    tmp, swing = files
    (tmp / "body.toml").write_text(text)
    done = run_main(main, "--trajectory", swing, "--model", "dynamic", "--body", tmp / "body.toml", "--out",
                    tmp / "out")
    assert done.returncode == 2 and words in done.stderr, done.stderr
    assert "body.toml" in done.stderr
    assert sorted(os.listdir(tmp)) == ["body.toml", "no_gravity.toml", "swing.csv"]   # nothing written, nor staged


@pytest.mark.parametrize("extra, words", [
    (["--model", "static"], "--body: the floating body needs --model dynamic"),
    (["--model", "kinematic"], "--body: the floating body needs --model dynamic"),
    (["--model", "dynamic", "--base", "base.csv"], "--body and --base"),
    (["--model", "dynamic", "--can", "--sim", "--plant"], "--plant with --body"),
])
def test_body_options_that_do_not_go_together_exit_2(files, extra, words):
    tmp, swing = files
    done = run_main(main, "--trajectory", swing, "--body", tmp / "body.toml", "--out", tmp / "out", *extra)
    assert done.returncode == 2 and words in done.stderr, done.stderr
    assert not (tmp / "out").exists()


def test_run_takes_a_body_or_a_file(files):
    tmp, swing = files
    with pytest.raises(usrt.InputError, match="the static model"):
        usrt.run(swing, model="static", body=str(tmp / "body.toml"))
    with pytest.raises(usrt.InputError, match="body_state: a body file holds its own"):
        usrt.run(swing, model="dynamic", body=str(tmp / "body.toml"), body_state=usrt.BodyState())
    with pytest.raises(usrt.InputError, match="no body is given"):
        usrt.run(swing, model="dynamic", body_state=usrt.BodyState())
