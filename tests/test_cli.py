"""usrt-run end to end and on every malformed input: in-process through usrt.cli.main, and
once as the installed console script."""

import csv
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import usrt
from helpers import EXAMPLES, run_main
from usrt import cli

JOINTS = [f"phi{i}" for i in range(1, 7)] + [f"theta{i}" for i in range(1, 7)]
CABLES = [f"d{j}_{k}" for k in (1, 2) for j in (1, 2, 3)]
HEADER = ["t"] + JOINTS + [f"T{j}_{k}" for k in (1, 2) for j in (1, 2, 3)] + CABLES + ["pair_1", "pair_2", "status"]


def run(*args, cwd=None):
    return run_main(cli.main, *args, cwd=cwd)


def read_solution(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def column(header, rows, name):
    i = header.index(name)
    return np.array([float(r[i]) if r[i] else np.nan for r in rows])


@pytest.mark.parametrize("example", ["sweep", "pitch_nod", "s_curve"])
def test_examples_end_to_end(example, tmp_path):
    out = tmp_path / "out"
    p = run("--trajectory", os.path.join(EXAMPLES, example + ".csv"), "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert "Wrote" in p.stdout
    header, rows = read_solution(out / "solution.csv")
    assert header == HEADER
    assert all(r[-1] == "converged" for r in rows)
    tensions = np.stack([column(header, rows, f"T{j}_{k}") for k in (1, 2) for j in (1, 2, 3)])
    assert np.isfinite(tensions).all() and tensions.min() >= -1e-9
    # units: the CSV angles are the input's radians, displacements metres
    tail = usrt.Tail()
    q = np.stack([column(header, rows, c) for c in JOINTS], axis=1)
    d = np.stack([column(header, rows, c) for c in CABLES], axis=1)
    np.testing.assert_allclose(d[::50], [tail.cable_displacements(x).T.ravel() for x in q[::50]], atol=1e-12)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == "static" and summary["failed_samples"] == 0
    assert not list(out.glob(".*.tmp"))
    if example == "sweep":
        switches = [s for s in summary["pair_switches"] if s["segment"] == 2]
        assert [(s["from"], s["to"]) for s in switches] == [([1, 2], [2, 3]), ([2, 3], [1, 3])]
        assert abs((switches[0]["t"] + switches[1]["t"]) / 2 - 0.25) < 2e-3


def test_default_output_directory_and_console_script(tmp_path):
    exe = os.path.join(os.path.dirname(sys.executable), "usrt-run")
    p = subprocess.run([exe, "--trajectory", os.path.join(EXAMPLES, "sweep.csv"), "--quiet"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout == ""
    assert (tmp_path / "usrt-out" / "sweep" / "solution.csv").exists()


def test_help_documents_units():
    p = run("--help")
    assert p.returncode == 0
    for words in ["--trajectory", "--model", "--params", "rad", "(m)"]:
        assert words in p.stdout


def write(path, text):
    path.write_text(text)
    return str(path)


GOOD_HEADER = "t," + ",".join(JOINTS)


def row(t, theta=0.1):
    return f"{t}," + ",".join(["0"] * 6) + "," + ",".join([str(theta)] * 6)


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
        (GOOD_HEADER.replace(",theta6", "") + "\n", "missing joint column 'theta6'"),
        ("t,d1_1,d2_1\n0,0,0\n", "segment 2 needs all three cable columns or the two tensioned ones, got 0"),
        (GOOD_HEADER + "\n" + row(0) + "\n" + row(0.001, theta=0.7) + "\n",
         "bad.csv:3: joint 1 bends 40.107 deg, beyond the stop at 35.000 deg"),
        ("", "no header row"),
    ],
)
def test_malformed_trajectories_exit_2_and_write_nothing(tmp_path, text, words):
    path = write(tmp_path / "bad.csv", text)
    out = tmp_path / "out"
    p = run("--trajectory", path, "--out", str(out))
    assert p.returncode == 2
    assert words in p.stderr, p.stderr
    assert not out.exists()


def test_missing_file_and_bad_parameters(tmp_path):
    out = tmp_path / "out"
    p = run("--trajectory", str(tmp_path / "nope.csv"), "--out", str(out))
    assert p.returncode == 2 and "cannot read trajectory" in p.stderr
    sweep = os.path.join(EXAMPLES, "sweep.csv")
    for text, words in [("k_exx = [0, 0, 0, 0, 0, 0]\n", "unknown parameter 'k_exx'; did you mean 'k_ex'?"),
                        ("beta_lim = 2.0\n", "beta_lim"),
                        ("mass = [1, 2]\n", "mass gives the number of links"),
                        ("g = \n", "params.toml")]:
        params = write(tmp_path / "params.toml", text)
        p = run("--trajectory", sweep, "--params", params, "--out", str(out))
        assert p.returncode == 2 and words in p.stderr, p.stderr
        assert not out.exists()


def test_degree_columns_match_radians(tmp_path):
    deg = "t," + ",".join(c + "_deg" for c in JOINTS) + "\n" + "0," + ",".join(["0"] * 6 + ["10"] * 6) + "\n"
    rad = GOOD_HEADER + "\n" + row(0, np.radians(10)) + "\n"
    a, b = tmp_path / "a", tmp_path / "b"
    assert run("--trajectory", write(tmp_path / "deg.csv", deg), "--out", str(a)).returncode == 0
    assert run("--trajectory", write(tmp_path / "rad.csv", rad), "--out", str(b)).returncode == 0
    ha, ra = read_solution(a / "solution.csv")
    hb, rb = read_solution(b / "solution.csv")
    np.testing.assert_allclose([float(x) for x in ra[0][1:25]], [float(x) for x in rb[0][1:25]], atol=1e-12)


def test_kinematic_then_static_round_trip(tmp_path):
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
    p = run("--trajectory", src, "--model", "kinematic", "--params", params, "--out", str(kin))
    assert p.returncode == 0, p.stderr
    header, rows = read_solution(kin / "solution.csv")
    assert all(r[-1] == "kinematic" for r in rows)
    d_lines = ["t," + ",".join(CABLES)] + [",".join([r[0]] + [r[header.index(c)] for c in CABLES]) for r in rows]
    dsrc = write(tmp_path / "cables.csv", "\n".join(d_lines) + "\n")
    sta = tmp_path / "sta"
    p = run("--trajectory", dsrc, "--params", params, "--out", str(sta))
    assert p.returncode == 0, p.stderr
    hs, rs = read_solution(sta / "solution.csv")
    q_in = np.stack([column(header, rows, c) for c in JOINTS], axis=1)
    q_out = np.stack([column(hs, rs, c) for c in JOINTS], axis=1)
    np.testing.assert_allclose(q_out, q_in, atol=1e-8)


def test_four_cable_columns_fix_the_pairs(tmp_path):
    tail = usrt.Tail()
    q = np.zeros(12)
    q[6:] = np.radians(12.0)
    d = tail.cable_displacements(q)
    text = "t,d2_1,d3_1,d1_2,d2_2\n" + f"0,{d[1, 0]:.17g},{d[2, 0]:.17g},{d[0, 1]:.17g},{d[1, 1]:.17g}\n"
    out = tmp_path / "out"
    p = run("--trajectory", write(tmp_path / "four.csv", text), "--out", str(out))
    assert p.returncode == 0, p.stderr
    header, rows = read_solution(out / "solution.csv")
    assert rows[0][header.index("pair_1")] == "23" and rows[0][header.index("pair_2")] == "12"


def test_dynamic_model_on_the_sweep(tmp_path):
    out = tmp_path / "out"
    p = run("--trajectory", os.path.join(EXAMPLES, "sweep.csv"), "--model", "dynamic", "--out", str(out))
    assert p.returncode == 0, p.stderr
    header, rows = read_solution(out / "solution.csv")
    assert header == HEADER and all(r[-1] == "dynamic" for r in rows)
    tensions = np.stack([column(header, rows, f"T{j}_{k}") for k in (1, 2) for j in (1, 2, 3)])
    assert tensions.min() >= -1e-6 and tensions.max() > 1.0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == "dynamic" and summary["solver"]["steps"] > 0
    seg2 = [s for s in summary["pair_switches"] if s["segment"] == 2]
    assert seg2[0]["from"] == [1, 2] and seg2[-1]["to"] == [1, 3]


def test_dynamic_model_refuses_four_cable_columns(tmp_path):
    text = "t,d2_1,d3_1,d1_2,d2_2\n0,0,0,0,0\n0.1,0,0,0,0\n"
    p = run("--trajectory", write(tmp_path / "four.csv", text), "--model", "dynamic", "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "all six cable columns" in p.stderr
    assert not (tmp_path / "o").exists()


def test_setpoints_and_plots(tmp_path):
    out = tmp_path / "out"
    p = run("--trajectory", os.path.join(EXAMPLES, "sweep.csv"), "--out", str(out), "--plot",
            "--snapshots", "0,0.25,0.5")
    assert p.returncode == 0, p.stderr
    header, rows = read_solution(out / "setpoints.csv")
    assert header[:4] == ["t", "m1_counts", "m1_velocity", "m1_torque"] and len(rows) == 501
    assert all(float(r[header.index("m5_torque")]) <= 0 for r in rows)  # tension held against
    for name in ("joint_angles", "tensions", "displacements", "snapshots"):
        assert (out / f"{name}.png").stat().st_size > 20_000
    assert oct((out / "solution.csv").stat().st_mode & 0o777) != "0o600"


def test_animation_has_a_frame_per_sample(tmp_path):
    from PIL import Image

    # a short trajectory: one frame a sample (the animation draws at most 60)
    with open(os.path.join(EXAMPLES, "sweep.csv")) as f:
        lines = [line for line in f if not line.startswith("#")]
    short = write(tmp_path / "short.csv", "".join(lines[:1] + lines[1::100]))
    gif = tmp_path / "tail.gif"
    p = run("--trajectory", short, "--out", str(tmp_path / "out"), "--animate", str(gif), "--quiet")
    assert p.returncode == 0, p.stderr
    with Image.open(gif) as image:
        assert image.format == "GIF" and image.n_frames == 6


def test_figures_without_matplotlib_are_refused_before_solving(tmp_path, monkeypatch):
    import importlib.util

    find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "matplotlib" else find_spec(name, *a))
    p = run("--trajectory", os.path.join(EXAMPLES, "sweep.csv"), "--out", str(tmp_path / "out"), "--plot")
    assert p.returncode == 2 and "pip install 'usrt[plot]'" in p.stderr
    assert not (tmp_path / "out").exists()


def test_spring_choice_and_module_errors(tmp_path):
    out = tmp_path / "out"
    sweep = os.path.join(EXAMPLES, "sweep.csv")
    p = run("--trajectory", sweep, "--springs", "horizontal", "--out", str(out), "--quiet")
    assert p.returncode == 0, p.stderr
    module = tmp_path / "m.toml"
    module.write_text("[defaults]\ntorque_limit = 0.001\n")  # far too weak
    bad = tmp_path / "bad"
    p = run("--trajectory", sweep, "--module", str(module), "--out", str(bad))
    assert p.returncode == 2 and "sweep.csv: line 3: motor" in p.stderr and "torque" in p.stderr
    assert not bad.exists()
    module.write_text("[defaults]\nspool_radiuss = 0.01\n")
    p = run("--trajectory", sweep, "--module", str(module), "--out", str(bad))
    assert p.returncode == 2 and "did you mean 'spool_radius'" in p.stderr and not bad.exists()
    p = run("--trajectory", sweep, "--snapshots", "0,9", "--out", str(bad))
    assert p.returncode == 2 and "9.0 s is outside" in p.stderr and not bad.exists()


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
    bar = cli.Progress(100, enabled)
    bar.start -= elapsed
    bar.update(50)
    bar.close()
    assert ("50/100" in term.text) == shown
