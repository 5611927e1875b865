"""usrt-springs end to end (in-process, ``main(argv)``; a subprocess where the pipe itself is tested)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import usrt
from usrt.springs import design
from usrt.springs_cli import main


def run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_table_has_a_column_per_method_and_a_row_per_joint(capsys):
    code, out, err = run(capsys)
    assert code == 0, err
    lines = out.splitlines()
    assert "zero" in lines[1] and "vertical (free)" in lines[1] and "horizontal (k>=0)" in lines[1]
    rows = [line.split() for line in lines[2:8]]
    assert [r[0] for r in rows] == [str(i) for i in range(1, 7)]
    expected = design(usrt.Parameters(), "horizontal", True).k
    np.testing.assert_allclose([float(r[-1]) for r in rows], expected, atol=0.051)
    assert "spring checks passed" in out


def test_json_and_filters(capsys):
    code, out, err = run(capsys, "--method", "horizontal", "--constrained", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert [(x["method"], x["constrained"]) for x in d["designs"]] == [("horizontal", True)]
    x = d["designs"][0]
    assert len(x["k_ex"]) == 6 and min(x["k_ex"]) >= 0
    assert {"magnitude", "difference", "objective"} <= set(x["segments"][0])
    code, out, _ = run(capsys, "--method", "vertical", "--unconstrained", "--json")
    assert [x["constrained"] for x in json.loads(out)["designs"]] == [False]


def test_weights_and_params(tmp_path, capsys):
    params = tmp_path / "p.toml"
    params.write_text("mass = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]\n")
    a = json.loads(run(capsys, "--method", "horizontal", "--constrained", "--json")[1])["designs"][0]["k_ex"]
    b = json.loads(run(capsys, "--method", "horizontal", "--constrained", "--json", "--weights", "2:3,0.2,0.5,4")[1])
    assert b["designs"][0]["k_ex"][:3] == a[:3] and b["designs"][0]["k_ex"][3:] != a[3:]
    c = json.loads(run(capsys, "--method", "zero", "--json", "--params", str(params))[1])["designs"][0]["k_ex"]
    np.testing.assert_allclose(c, usrt.springs.zero_actuation(usrt.Parameters(mass=[0.1] * 6)), rtol=1e-12)


def test_the_objective_line_is_the_weighted_sum_it_prints(capsys):
    """Under weights each printed equation holds: objective = sum of weight * term."""
    code, out, _ = run(capsys, "--method", "horizontal", "--constrained", "--weights", "2:3,0.2,0.5,4")
    assert code == 0
    line = next(x for x in out.splitlines() if "horizontal (k>=0) (horizontal sweep)" in x)
    for part in line.split(": ", 1)[1].split("; "):
        total, terms = part.split(": ")[1].split(" = ")
        value = 0.0
        for term in terms.replace(" [A]", "").replace(" [B]", "").split(" + "):
            w, _, v = term.rpartition("*")
            value += (float(w) if w else 1.0) * float(v)
        assert value == pytest.approx(float(total), abs=2e-3 * (1 + value)), part
    assert "3*" in line and "0.2*" in line and "4*" in line


@pytest.mark.parametrize(
    "args, words",
    [
        (["--weights", "1,x"], "--weights '1,x'"),
        (["--weights", "3:1,1"], "segment 3 is not in 1..2"),
        (["--weights", "1,1,1"], "expected 2 or 4"),
        (["--weights", "0,0"], "every weight is 0"),
        (["--points", "100"], "odd"),
        (["--allowed-extension", "-1"], "--allowed-extension"),
        (["--method", "zero", "--constrained"], "--constrained: the zero method solves in closed form"),
        (["--plot", "no/such/folder/springs.png"], "does not exist"),
        (["--plot", "springs.xyz"], "unknown figure format .xyz"),
    ],
)
def test_bad_input_exits_2(args, words, capsys):
    code, out, err = run(capsys, *args)
    assert code == 2 and words in err, err
    assert out == ""


def test_bad_parameter_file_names_the_field(tmp_path, capsys):
    f = tmp_path / "p.toml"
    f.write_text("l_spg0 = -1.0\n")
    code, _, err = run(capsys, "--params", str(f))
    assert code == 2 and "l_spg0" in err


def test_failed_optimisation_names_the_segment(tmp_path, capsys):
    f = tmp_path / "p.toml"
    f.write_text("p2 = [0.0, 0.0, -0.075]\n")
    code, _, err = run(capsys, "--method", "vertical", "--params", str(f))
    assert code == 1 and "segment 1" in err


def test_no_gravity_gives_no_design_and_says_so(tmp_path, capsys):
    f = tmp_path / "p.toml"
    f.write_text("g = 0.0\n")
    code, out, err = run(capsys, "--method", "zero", "--params", str(f))
    k = usrt.springs.zero_actuation(usrt.Parameters(g=0.0))
    if np.isfinite(k).all():  # the closed form may give a finite design: then it is printed
        assert code == 0 and "nan" not in out
    else:
        assert code == 1 and "no finite stiffness" in err and "spring checks passed" not in out


def test_failed_spring_checks_exit_1(capsys):
    code, out, err = run(capsys, "--method", "horizontal", "--constrained", "--allowed-extension", "0.001")
    assert code == 1
    assert "spring checks failed:" in out and "allowed 1.0 mm" in out
    assert "spring checks failed for horizontal (k>=0)" in err


def test_plot(tmp_path, capsys):
    out = tmp_path / "springs.png"
    code, _, err = run(capsys, "--plot", str(out))
    assert code == 0, err
    assert out.stat().st_size > 20_000


def test_a_closed_pipe_ends_quietly():
    """``usrt-springs | head``: the reader has gone when the table is printed; no
    traceback, exit 141 (SIGPIPE's)."""
    exe = os.path.join(os.path.dirname(sys.executable), "usrt-springs")
    read_end, write_end = os.pipe()
    os.close(read_end)  # before anything is written: every write fails with EPIPE
    p = subprocess.run([exe, "--method", "zero"], stdout=write_end, stderr=subprocess.PIPE, timeout=60)
    os.close(write_end)
    assert p.returncode == 141
    assert p.stderr.decode() == ""
