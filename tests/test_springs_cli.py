"""usrt-springs end to end: in-process through usrt.springs_cli.main, and once as the
installed console script."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import usrt
from helpers import run_main
from usrt import springs_cli
from usrt.springs import design


def run(*args):
    return run_main(springs_cli.main, *args)


def test_table_has_a_column_per_method_and_a_row_per_joint():
    exe = os.path.join(os.path.dirname(sys.executable), "usrt-springs")
    p = subprocess.run([exe], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert "zero" in lines[1] and "vertical (free)" in lines[1] and "horizontal (k>=0)" in lines[1]
    rows = [line.split() for line in lines[2:8]]
    assert [r[0] for r in rows] == [str(i) for i in range(1, 7)]
    expected = design(usrt.Parameters(), "horizontal", True).k
    np.testing.assert_allclose([float(r[-1]) for r in rows], expected, atol=0.051)
    assert "spring checks passed" in p.stdout


def test_json_and_filters():
    p = run("--method", "horizontal", "--constrained", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert [(d["method"], d["constrained"]) for d in out["designs"]] == [("horizontal", True)]
    d = out["designs"][0]
    assert len(d["k_ex"]) == 6 and min(d["k_ex"]) >= 0
    assert {"magnitude", "difference", "objective"} <= set(d["segments"][0])
    p = run("--method", "vertical", "--unconstrained", "--json")
    assert [x["constrained"] for x in json.loads(p.stdout)["designs"]] == [False]


def test_weights_and_params(tmp_path):
    params = tmp_path / "p.toml"
    params.write_text("mass = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]\n")
    a = json.loads(run("--method", "horizontal", "--constrained", "--json").stdout)["designs"][0]["k_ex"]
    b = json.loads(run("--method", "horizontal", "--constrained", "--json", "--weights", "2:3,0.2,0.5,4").stdout)
    assert b["designs"][0]["k_ex"][:3] == a[:3] and b["designs"][0]["k_ex"][3:] != a[3:]
    c = json.loads(run("--method", "zero", "--json", "--params", str(params)).stdout)["designs"][0]["k_ex"]
    np.testing.assert_allclose(c, usrt.springs.zero_actuation(usrt.Parameters(mass=[0.1] * 6)), rtol=1e-12)


@pytest.mark.parametrize(
    "args, words",
    [
        (["--weights", "1,x"], "--weights '1,x'"),
        (["--weights", "3:1,1"], "segment 3 is not in 1..2"),
        (["--weights", "1,1,1"], "expected 2 or 4"),
        (["--points", "100"], "odd"),
        (["--allowed-extension", "-1"], "--allowed-extension"),
    ],
)
def test_bad_input_exits_2(args, words):
    p = run(*args)
    assert p.returncode == 2 and words in p.stderr, p.stderr


def test_bad_parameter_file_names_the_field(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("l_spg0 = -1.0\n")
    p = run("--params", str(f))
    assert p.returncode == 2 and "l_spg0" in p.stderr


def test_failed_optimisation_names_the_segment(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("p2 = [0.0, 0.0, -0.075]\n")
    p = run("--method", "vertical", "--params", str(f))
    assert p.returncode == 1 and "segment 1" in p.stderr


def test_plot(tmp_path):
    out = tmp_path / "springs.png"
    p = run("--plot", str(out))
    assert p.returncode == 0, p.stderr
    assert out.stat().st_size > 20_000
