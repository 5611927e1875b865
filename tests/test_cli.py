"""usrt-run end to end (in-process, ``main(argv)``) and on every malformed input."""

import io
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import usrt
from helpers import EXAMPLES, csv_comments, csv_rows
from usrt.cli import main

SWEEP = os.path.join(EXAMPLES, "sweep.csv")
JOINTS = [f"phi{i}" for i in range(1, 7)] + [f"theta{i}" for i in range(1, 7)]
CABLES = [f"d{j}_{k}" for k in (1, 2) for j in (1, 2, 3)]
TENSIONS = [f"T{j}_{k}" for k in (1, 2) for j in (1, 2, 3)]
MOTOR_TENSIONS = [f"Tm{j}_{k}" for k in (1, 2) for j in (1, 2, 3)]
HEADER = ["t"] + JOINTS + TENSIONS + MOTOR_TENSIONS + CABLES + ["tip_x", "tip_y", "tip_z", "Fb_x", "Fb_y", "Fb_z",
                                                                "Mb_x", "Mb_y", "Mb_z", "angle_error", "pair_1",
                                                                "pair_2", "status"]


def usrt_run(capsys, *args):
    """(exit status, stdout, stderr) of usrt-run in this process."""
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def column(rows, name):
    return np.array([float(r[name]) if r[name] else np.nan for r in rows])


def write(path, text):
    path.write_text(text)
    return str(path)


GOOD_HEADER = "t," + ",".join(JOINTS)


def row(t, theta=0.1):
    return f"{t}," + ",".join(["0"] * 6) + "," + ",".join([str(theta)] * 6)


@pytest.mark.parametrize("example", ["sweep", "pitch_nod", "s_curve"])
def test_examples_end_to_end(example, tmp_path, capsys):
    out = tmp_path / "out"
    code, stdout, stderr = usrt_run(capsys, "--trajectory", os.path.join(EXAMPLES, example + ".csv"), "--out", str(out))
    assert code == 0, stderr
    assert "Wrote" in stdout
    rows = csv_rows(out / "solution.csv")
    assert list(rows[0]) == HEADER
    assert all(r["status"] == "converged" for r in rows)
    tensions = np.stack([column(rows, c) for c in TENSIONS])
    assert np.isfinite(tensions).all() and tensions.min() >= -1e-9
    # without cable friction the motors pull what the tie-offs hold
    assert (np.stack([column(rows, c) for c in MOTOR_TENSIONS]) == tensions).all()
    # units: the CSV angles are the input's radians, displacements metres (10 significant digits)
    tail = usrt.Tail()
    q = np.stack([column(rows, c) for c in JOINTS], axis=1)
    d = np.stack([column(rows, c) for c in CABLES], axis=1)
    np.testing.assert_allclose(d[::50], [tail.cable_displacements(x).T.ravel() for x in q[::50]], atol=1e-10)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == "static" and summary["failed_samples"] == 0
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging folder left
    if example == "sweep":
        switches = [s for s in summary["pair_switches"] if s["segment"] == 2]
        assert [(s["from"], s["to"]) for s in switches] == [("12", "23"), ("23", "13")]
        assert abs((switches[0]["t"] + switches[1]["t"]) / 2 - 0.25) < 2e-3


def test_default_output_folder_and_console_script(tmp_path):
    exe = os.path.join(os.path.dirname(sys.executable), "usrt-run")
    p = subprocess.run([exe, "--trajectory", SWEEP, "--quiet"], capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout == ""
    assert (tmp_path / "usrt-out" / "sweep" / "solution.csv").exists()


def test_help_documents_units(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    for words in ["--trajectory", "--model", "--params", "rad", "(m)", "standard input", "--fps", "--digits"]:
        assert words in text


@pytest.mark.parametrize(
    "text, words",
    [
        (GOOD_HEADER + "\n" + row(0) + "\n" + row(0.001).replace("0.1", "abc", 1) + "\n",
         "bad.csv:3: theta1 = 'abc' is not a number"),
        ("# comment\n" + GOOD_HEADER + ",speed\n", "bad.csv:2: unknown column 'speed'"),
        (GOOD_HEADER + "\n" + row(0) + "\n" + row(0) + "\n", "bad.csv:3: t = 0.0 does not increase"),
        (",".join(JOINTS) + "\n", "no time column 't'"),
        (GOOD_HEADER + ",d1_1\n", "not both"),
        (GOOD_HEADER + "\n", "header but no samples"),
        (GOOD_HEADER + "\n" + row(0) + ",7\n", "bad.csv:2: 14 values for 13 columns"),
        (GOOD_HEADER + "\n" + row(0).replace("0.1", "nan", 1) + "\n", "bad.csv:2: theta1 = 'nan' is not finite"),
        (GOOD_HEADER + "\n" + row(0) + "\n  \n" + row(0.1).replace("0.1", "inf") + "\n",
         "bad.csv:4: t = 'inf' is not finite"),
        (GOOD_HEADER.replace(",theta6", "") + "\n", "missing joint column 'theta6'"),
        ("t,d1_1,d2_1\n0,0,0\n", "segment 2 needs all three cable columns or the two tensioned ones, got 0"),
        (GOOD_HEADER + "\n" + row(0) + "\n" + row(0.001, theta=0.7) + "\n",
         "bad.csv:3: joint 1 bends 40.107 deg, beyond the stop at 35.000 deg"),
        ("", "no header row"),
        (GOOD_HEADER.replace(",", ";") + "\n" + row(0).replace(",", ";") + "\n",
         "bad.csv:1: the file is semicolon-separated; usrt reads comma-separated values"),
        (GOOD_HEADER.replace(",", "\t") + "\n" + row(0).replace(",", "\t") + "\n", "bad.csv:1: the file is tab-separated"),
        (GOOD_HEADER + "\n" + row(0).replace("0.1", "1" * 200_000, 1) + "\n",
         "bad.csv:2: theta1 = '1111111111111111111111111111111111111111...' is not finite"),
        ('"' + "t" * 140_000 + "\n", "bad.csv:1: the header is not CSV"),
    ],
)
def test_malformed_trajectories_exit_2_and_write_nothing(tmp_path, capsys, text, words):
    path = write(tmp_path / "bad.csv", text)
    out = tmp_path / "out"
    code, _, stderr = usrt_run(capsys, "--trajectory", path, "--out", str(out))
    assert code == 2
    assert words in stderr, stderr
    assert stderr.startswith("usrt-run: error: ") and "Traceback" not in stderr
    assert not out.exists()


def test_a_byte_order_mark_is_accepted(tmp_path, capsys):
    """Spreadsheet exports start with U+FEFF; the file reads as the same file without it."""
    text = GOOD_HEADER + "\n" + row(0) + "\n" + row(0.01, 0.12) + "\n"
    plain, marked = tmp_path / "plain.csv", tmp_path / "marked.csv"
    plain.write_text(text)
    marked.write_bytes(b"\xef\xbb\xbf" + text.encode())
    assert usrt_run(capsys, "--trajectory", str(plain), "--out", str(tmp_path / "a"))[0] == 0
    assert usrt_run(capsys, "--trajectory", str(marked), "--out", str(tmp_path / "b"))[0] == 0
    a, b = csv_rows(tmp_path / "a" / "solution.csv"), csv_rows(tmp_path / "b" / "solution.csv")
    assert a == b


def test_the_trajectory_from_standard_input(tmp_path, capsys, monkeypatch):
    with open(SWEEP, "rb") as f:
        data = f.read()
    monkeypatch.setattr(sys, "stdin", type("Stdin", (), {"buffer": io.BytesIO(data)})())
    code, stdout, _ = usrt_run(capsys, "--trajectory", "-", "--out", str(tmp_path / "piped"))
    assert code == 0 and stdout.startswith("stdin: 501 samples")
    assert usrt_run(capsys, "--trajectory", SWEEP, "--out", str(tmp_path / "file"))[0] == 0
    piped, direct = csv_rows(tmp_path / "piped" / "solution.csv"), csv_rows(tmp_path / "file" / "solution.csv")
    assert piped == direct
    assert json.loads((tmp_path / "piped" / "summary.json").read_text())["trajectory"] == "-"


def test_missing_file_and_bad_parameters(tmp_path, capsys):
    out = tmp_path / "out"
    code, _, err = usrt_run(capsys, "--trajectory", str(tmp_path / "nope.csv"), "--out", str(out))
    assert code == 2 and "cannot read trajectory" in err
    for text, words in [("k_exx = [0, 0, 0, 0, 0, 0]\n", "unknown parameter 'k_exx'; did you mean 'k_ex'?"),
                        ("beta_lim = 2.0\n", "beta_lim"),
                        ("mass = [1, 2]\n", "mass gives the number of links"),
                        ("g = \n", "params.toml"),
                        # booleans and strings are not numbers (TOML keeps them apart; so does usrt)
                        ("g = true\n", "Parameters.g: expected real numbers, got True"),
                        ('g = "9.81"\n', "Parameters.g: expected real numbers, got '9.81'"),
                        ('k_ex = [1, 2, 3, 4, 5, "6"]\n', "Parameters.k_ex: expected real numbers"),
                        ("tie_off = [true, 6]\n", "Parameters.tie_off: expected real numbers")]:
        params = write(tmp_path / "params.toml", text)
        code, _, err = usrt_run(capsys, "--trajectory", SWEEP, "--params", params, "--out", str(out))
        assert code == 2 and words in err, err
        assert not out.exists()


def test_degree_columns_match_radians(tmp_path, capsys):
    deg = "t," + ",".join(c + "_deg" for c in JOINTS) + "\n" + "0," + ",".join(["0"] * 6 + ["10"] * 6) + "\n"
    rad = GOOD_HEADER + "\n" + row(0, np.radians(10)) + "\n"
    a, b = tmp_path / "a", tmp_path / "b"
    assert usrt_run(capsys, "--trajectory", write(tmp_path / "deg.csv", deg), "--out", str(a))[0] == 0
    assert usrt_run(capsys, "--trajectory", write(tmp_path / "rad.csv", rad), "--out", str(b))[0] == 0
    ra, rb = csv_rows(a / "solution.csv"), csv_rows(b / "solution.csv")
    np.testing.assert_allclose([column(ra, c) for c in JOINTS + TENSIONS], [column(rb, c) for c in JOINTS + TENSIONS],
                               atol=1e-9)


def test_kinematic_then_static_round_trip(tmp_path, capsys):
    """Without gravity and extension springs, a shape uniform within each segment is
    what the static model makes of its own cable displacements."""
    params = write(tmp_path / "params.toml", "g = 0.0\nk_ex = [0, 0, 0, 0, 0, 0]\n")
    t = np.linspace(0, 2.0, 21)
    phi = np.radians(6.0) * np.sin(2 * np.pi * t / 2.0)
    th1, th2 = np.radians(10.0) * t / 2.0, -np.radians(8.0) * t / 2.0
    lines = [GOOD_HEADER] + [",".join(f"{v:.17g}" for v in [t[s]] + [phi[s]] * 6 + [th1[s]] * 3 + [th2[s]] * 3)
                             for s in range(len(t))]
    src = write(tmp_path / "uniform.csv", "\n".join(lines) + "\n")
    kin = tmp_path / "kin"
    code, _, err = usrt_run(capsys, "--trajectory", src, "--model", "kinematic", "--params", params, "--out", str(kin),
                            "--digits", "17")
    assert code == 0, err
    rows = csv_rows(kin / "solution.csv")
    assert all(r["status"] == "kinematic" and r["pair_1"] == "" and r["angle_error"] == "" for r in rows)
    d_lines = ["t," + ",".join(CABLES)] + [",".join([r["t"]] + [r[c] for c in CABLES]) for r in rows]
    dsrc = write(tmp_path / "cables.csv", "\n".join(d_lines) + "\n")
    sta = tmp_path / "sta"
    code, _, err = usrt_run(capsys, "--trajectory", dsrc, "--params", params, "--out", str(sta))
    assert code == 0, err
    rs = csv_rows(sta / "solution.csv")
    q_in = np.stack([column(rows, c) for c in JOINTS], axis=1)
    q_out = np.stack([column(rs, c) for c in JOINTS], axis=1)
    np.testing.assert_allclose(q_out, q_in, atol=1e-8)


def test_four_cable_columns_fix_the_pairs(tmp_path, capsys):
    tail = usrt.Tail()
    q = np.zeros(12)
    q[6:] = np.radians(12.0)
    d = tail.cable_displacements(q)
    text = "t,d2_1,d3_1,d1_2,d2_2\n" + f"0,{d[1, 0]:.17g},{d[2, 0]:.17g},{d[0, 1]:.17g},{d[1, 1]:.17g}\n"
    out = tmp_path / "out"
    code, _, err = usrt_run(capsys, "--trajectory", write(tmp_path / "four.csv", text), "--out", str(out))
    assert code == 0, err
    r = csv_rows(out / "solution.csv")[0]
    assert r["pair_1"] == "23" and r["pair_2"] == "12"


def test_displacements_in_millimetres_are_refused_before_any_solve(tmp_path, capsys):
    """A cable moves at most a few centimetres with every joint within its stops; 12 m is
    a file typed in millimetres, refused with the bound, at once."""
    from usrt.reachable import displacement_bounds

    bounds = displacement_bounds(usrt.Tail())
    # the bound is the engine's: a uniform bend at the stop reaches within it, a larger one beyond
    tail = usrt.Tail()
    beta = usrt.Parameters().beta_lim
    q = np.zeros(12)
    q[6:] = beta
    assert (np.abs(tail.cable_displacements(q)) <= bounds).all()
    assert bounds.max() < 0.2
    text = "t," + ",".join(CABLES) + "\n0," + ",".join(["0"] * 6) + "\n0.01,12.5,0,0,0,0,0\n"
    code, _, err = usrt_run(capsys, "--trajectory", write(tmp_path / "mm.csv", text), "--out", str(tmp_path / "o"))
    assert code == 2
    assert f"mm.csv:3: d1_1 = 12.5 m is beyond the {bounds[0, 0]:.4f} m cable 1 of segment 1 can move" in err
    assert "millimetres" in err and not (tmp_path / "o").exists()


def test_dynamic_model_on_the_sweep(tmp_path, capsys):
    out = tmp_path / "out"
    code, _, err = usrt_run(capsys, "--trajectory", SWEEP, "--model", "dynamic", "--out", str(out))
    assert code == 0, err
    rows = csv_rows(out / "solution.csv")
    velocities = ["d" + c for c in JOINTS]
    assert list(rows[0]) == HEADER[:13] + velocities + HEADER[13:] and all(r["status"] == "dynamic" for r in rows)
    tensions = np.stack([column(rows, c) for c in TENSIONS])
    assert tensions.min() >= -1e-6 and tensions.max() > 1.0
    # the joint velocities integrate to the angles (a taut cable's impulse makes v jump, q not)
    t = column(rows, "t")
    q = np.stack([column(rows, c) for c in JOINTS], axis=1)
    v = np.stack([column(rows, c) for c in velocities], axis=1)
    integral = np.concatenate([np.zeros((1, 12)), np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t)[:, None], axis=0)])
    assert np.abs(q - q[0] - integral).max() < 1e-3 and np.abs(v).max() > 1.0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == "dynamic" and summary["solver"]["steps"] > 0
    seg2 = [s for s in summary["pair_switches"] if s["segment"] == 2]
    assert seg2[0]["from"] == "12" and seg2[-1]["to"] == "13"


def test_dynamic_model_refuses_four_cable_columns(tmp_path, capsys):
    text = "t,d2_1,d3_1,d1_2,d2_2\n0,0,0,0,0\n0.1,0,0,0,0\n"
    code, _, err = usrt_run(capsys, "--trajectory", write(tmp_path / "four.csv", text), "--model", "dynamic",
                            "--out", str(tmp_path / "o"))
    assert code == 2 and "all six cable columns" in err
    assert not (tmp_path / "o").exists()


def test_setpoints_plots_and_animation(tmp_path, capsys):
    from PIL import Image

    out = tmp_path / "out"
    gif = tmp_path / "tail.gif"
    code, _, err = usrt_run(capsys, "--trajectory", SWEEP, "--out", str(out), "--plot", "--snapshots", "0,0.25,0.5",
                            "--animate", str(gif), "--fps", "10")
    assert code == 0, err
    rows = csv_rows(out / "setpoints.csv")
    assert list(rows[0])[:4] == ["t", "m1_counts", "m1_velocity", "m1_torque"] and len(rows) == 501
    assert csv_comments(out / "setpoints.csv")[1] == "units: s," + ",".join(["counts", "rad/s", "N m"] * 6)
    assert all(float(r["m5_torque"]) <= 0 for r in rows)  # tension held against
    for name in ("joint_angles", "tensions", "displacements", "body_wrench", "snapshots"):
        assert (out / f"{name}.png").stat().st_size > 20_000
    # real time: 0.5 s at 10 frames a second is 6 frames of 100 ms
    with Image.open(gif) as im:
        assert im.n_frames == 6 and im.info["duration"] == 100
    assert oct((out / "solution.csv").stat().st_mode & 0o777) != "0o600"
    assert oct(out.stat().st_mode & 0o777) != "0o700"


def test_spring_choice_and_module_errors(tmp_path, capsys):
    out = tmp_path / "out"
    code, _, err = usrt_run(capsys, "--trajectory", SWEEP, "--springs", "horizontal", "--out", str(out), "--quiet")
    assert code == 0, err
    module = tmp_path / "m.toml"
    bad = tmp_path / "bad"
    for text, words in [("[defaults]\ntorque_limit = 0.001\n", "sweep.csv: line 3: motor"),  # far too weak
                        ("[defaults]\nspool_radiuss = 0.01\n", "did you mean 'spool_radius'"),
                        ("[defaults]\ngear_ratio = true\n", "gear_ratio must be a finite number > 0, got True"),
                        ("[defaults]\ncounts_per_rev = true\n", "counts_per_rev must be a positive integer"),
                        ("[[motor]]\nname = 'a'\nsegment = 1\ncable = 1\n[[motor]]\nname = 'a'\nsegment = 1\n"
                         "cable = 2\n", "two motors are named 'a'")]:
        module.write_text(text)
        code, _, err = usrt_run(capsys, "--trajectory", SWEEP, "--module", str(module), "--out", str(bad))
        assert code == 2 and words in err, err
        assert not bad.exists()
    code, _, err = usrt_run(capsys, "--trajectory", SWEEP, "--plot", "--snapshots", "0,9", "--out", str(bad))
    assert code == 2 and "9.0 s is outside" in err and not bad.exists()


def test_the_summary_records_what_made_the_run(tmp_path, capsys):
    params = write(tmp_path / "p.toml", "g = 9.5\n")
    module = write(tmp_path / "m.toml", "slack_margin = 0.003\n[can]\nbitrate = 500000\n")
    args = ["--trajectory", SWEEP, "--params", params, "--springs", "vertical", "--module", module,
            "--out", str(tmp_path / "o"), "--quiet"]
    assert usrt_run(capsys, *args)[0] == 0
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["usrt_version"] == usrt.__version__
    assert s["command_line"] == "usrt-run " + " ".join(args)
    assert s["params_file"] == params and s["springs"] == "vertical"
    p = usrt.Parameters(g=9.5)
    assert s["parameters"]["g"] == 9.5
    np.testing.assert_allclose(s["parameters"]["k_ex"], usrt.springs.design(p, "vertical", constrained=True).k)
    assert s["module"]["file"] == module and s["module"]["bitrate"] == 500000 and s["module"]["slack_margin_m"] == 0.003
    assert s["files"] == ["setpoints.csv", "solution.csv", "summary.json"]
    run_id = s["run_id"]
    for name in ("solution.csv", "setpoints.csv"):
        assert run_id in csv_comments(tmp_path / "o" / name)[0]


@pytest.mark.parametrize("command", ["usrt.cli", "usrt.springs_cli", "usrt.workspace_cli", "firmware_sim.cli",
                                     "usrt.export.cli"])
def test_every_command_has_a_version(command, capsys):
    import importlib

    module = importlib.import_module(command)
    with pytest.raises(SystemExit) as e:
        module.main(["--version"])
    assert e.value.code == 0
    assert capsys.readouterr().out.strip().endswith(f"(usrt) {usrt.__version__}")


@pytest.mark.parametrize("args, words", [
    (["--plant"], "--plant: only with --can --sim"),
    (["--sim"], "--sim: only with --can"),
    (["--realtime"], "--realtime: only with --can --sim"),
    (["--sim-fault", "drop=0.1"], "--sim-fault: only with --can --sim"),
    (["--seed", "3"], "--seed: only with --can --sim"),
    (["--cable-stiffness", "1e4"], "--cable-stiffness: only with --can --sim --plant"),
    (["--rate", "100"], "--rate: only with --can"),
    (["-b", "500000"], "-b/--bitrate: only with --can"),
    (["--rtol", "0"], "--rtol: tolerances of the dynamic model; the static model has none"),
    (["--rtol", "-1"], "--rtol: tolerances of the dynamic model"),
    (["--atol", "nan", "--model", "kinematic"], "--atol: tolerances of the dynamic model; the kinematic model"),
    (["--rtol", "nan", "--model", "dynamic"], "--rtol nan: must be a finite number > 0"),
    (["--snapshots", "0.1"], "--snapshots: only with --plot or --export-mjcf"),
    (["--fps", "10"], "--fps: only with --animate"),
    (["--animate", "x.gif", "--fps", "100"], "--fps 100: at most 50"),
    (["--digits", "0"], "--digits 0: expected 1..17"),
    (["--can", "--sim", "--sim-fault", "silent=9@1"], "--sim-fault: node 9 is not a drive of the module"),
])
def test_options_that_would_be_ignored_are_refused(args, words, tmp_path, capsys):
    code, _, err = usrt_run(capsys, "--trajectory", SWEEP, *args, "--out", str(tmp_path / "o"))
    assert code == 2 and words in err, err
    assert not (tmp_path / "o").exists()


def test_joint_angles_the_cables_cannot_hold_are_reported(tmp_path, capsys):
    """A +-30 deg zigzag of neighbouring joints: a segment's cables set only its overall
    bend, so the solved shape is far from the commanded one -- and the run says so."""
    t = np.linspace(0, 0.1, 11)
    zig = np.radians(30.0) * np.array([1, -1, 1, -1, 1, -1])
    lines = [GOOD_HEADER] + [",".join(f"{v:.17g}" for v in [x] + [0.0] * 6 + list(zig * s / 10)) for s, x in
                             enumerate(t)]
    out = tmp_path / "o"
    code, _, err = usrt_run(capsys, "--trajectory", write(tmp_path / "zig.csv", "\n".join(lines) + "\n"),
                            "--out", str(out), "--quiet")
    rows = csv_rows(out / "solution.csv")
    q = np.stack([column(rows, c) for c in JOINTS], axis=1)
    q_des = np.zeros_like(q)
    q_des[:, 6:] = zig[None] * np.arange(11)[:, None] / 10
    np.testing.assert_allclose(column(rows, "angle_error"), np.abs(q - q_des).max(axis=1), atol=1e-9)
    summary = json.loads((out / "summary.json").read_text())["angle_error_rad"]
    assert summary["max"] > np.radians(20) and summary["line"] == 12
    assert code == 0 and "usrt-run: warning: the solved shape is up to" in err and "zig.csv:12" in err


def test_the_tip_position_is_the_last_disk(tmp_path, capsys):
    """At q = 0 the tip lies on the axis, 5 l_j2j + l_j2d beyond the first joint (the
    origin, docs/model.md section 1); every row's tip is the
    forward kinematics of its shape."""
    text = GOOD_HEADER + "\n" + row(0, 0.0) + "\n" + row(1.0, 0.1) + "\n"
    assert usrt_run(capsys, "--trajectory", write(tmp_path / "a.csv", text), "--out", str(tmp_path / "o"),
                    "--model", "kinematic")[0] == 0  # the shape is the commanded one
    rows = csv_rows(tmp_path / "o" / "solution.csv")
    p = usrt.Parameters()
    tip = np.stack([column(rows, f"tip_{x}") for x in "xyz"], axis=1)
    np.testing.assert_allclose(tip[0], [0, 0, 5 * p.l_j2j + p.l_j2d], atol=1e-9)
    q = np.array([[column(rows, c)[1] for c in JOINTS]])
    np.testing.assert_allclose(tip[1], usrt.Tail().kinematics(q[0])["disks"][-1], atol=1e-9)


def test_units_of_every_column_are_in_the_file_and_the_readme(tmp_path, capsys):
    from helpers import ROOT

    assert usrt_run(capsys, "--trajectory", SWEEP, "--model", "dynamic", "--out", str(tmp_path / "o"))[0] == 0
    header = list(csv_rows(tmp_path / "o" / "solution.csv")[0])
    units = csv_comments(tmp_path / "o" / "solution.csv")[1]
    assert units.startswith("units: ") and len(units[len("units: "):].split(",")) == len(header)
    with open(os.path.join(ROOT, "README.md")) as f:
        readme = f.read()
    for pattern in ("`t`", "`phi1..phi6`", "`dphi1..dtheta6`", "`T{j}_{k}`", "`d{j}_{k}`", "`tip_x, tip_y, tip_z`",
                    "`angle_error`", "`pair_1`, `pair_2`", "`status`"):
        assert pattern in readme, pattern


def test_a_failed_dynamic_run_says_why_and_no_nan(tmp_path, capsys):
    """Every cable hauled in 5 cm: no static start. The reason is printed, not only in the
    JSON; the summary line has no "nan" tension; no setpoints."""
    text = "t," + ",".join(CABLES) + "\n" + "".join(f"{0.01 * s:.2f}" + ",-0.05" * 6 + "\n" for s in range(5))
    out = tmp_path / "o"
    code, stdout, err = usrt_run(capsys, "--trajectory", write(tmp_path / "haul.csv", text), "--model", "dynamic",
                                 "--out", str(out))
    assert code == 1
    assert "usrt-run: 5 of 5 samples did not solve; first at haul.csv:2 (not_reached)" in err
    assert "usrt-run: the dynamic model stopped: simulate: the static start did not solve" in err
    assert "nan" not in stdout and "No sample solved, so no tensions" in stdout
    assert not (out / "setpoints.csv").exists()


class _Terminal:
    def __init__(self, tty):
        self.tty, self.text = tty, ""

    def isatty(self):
        return self.tty

    def write(self, s):
        self.text += s

    def flush(self):
        pass


@pytest.mark.parametrize("tty, enabled, elapsed, shown", [
    (True, True, 2.0, True),    # a long run on a terminal
    (True, True, 0.1, False),   # short runs stay quiet
    (False, True, 2.0, False),  # not a terminal
    (True, False, 2.0, False),  # --quiet
])
def test_progress_bar(monkeypatch, tty, enabled, elapsed, shown):
    from usrt import cli

    term = _Terminal(tty)
    monkeypatch.setattr(cli.sys, "stderr", term)
    bar = cli.Progress(enabled)
    bar.start -= elapsed
    bar.update("solve", 50, 100)
    bar.update("write", 10, 20)
    bar.close()
    assert ("solving" in term.text and "50/100" in term.text and "writing" in term.text) == shown


def test_figures_without_matplotlib_are_refused_before_solving(tmp_path, capsys, monkeypatch):
    import importlib.util

    find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "matplotlib" else find_spec(name, *a))
    code, _, err = usrt_run(capsys, "--trajectory", SWEEP, "--out", str(tmp_path / "out"), "--plot")
    assert code == 2 and "pip install 'usrt[plot]'" in err
    assert not (tmp_path / "out").exists()
