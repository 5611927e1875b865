"""usrt-sweep: the design file's grid and random sample, each run's row against usrt.run
itself, the same table serially and on a 2-worker LocalCluster row for row, a failing run
recorded while the others complete, an interrupted sweep keeping its finished rows and a
second one skipping them."""

import csv
import math
import os

import numpy as np
import pytest

import usrt
from usrt.design_sweep import load_design, sweep
from usrt.design_sweep.cli import main as sweep_main
from usrt.control import SetpointLimitError
from usrt.errors import InputError

from helpers import run_main


def nod(path, degrees=6.0, samples=21, duration=0.3):
    t = np.linspace(0.0, duration, samples)
    with open(path, "w") as f:
        f.write("t," + ",".join(f"phi{i}_deg" for i in range(1, 7)) + "," +
                ",".join(f"theta{i}_deg" for i in range(1, 7)) + "\n")
        for s in range(samples):
            f.write(f"{t[s]:.6f}," + ",".join([f"{degrees * np.sin(np.pi * t[s] / duration):.6f}"] * 6) + "," +
                    ",".join(["0"] * 6) + "\n")
    return path


def write_design(folder, body, trajectories=("nod.csv",)):
    for name in trajectories:
        if name == "bad.csv":
            with open(os.path.join(folder, name), "w") as f:
                f.write("t,phi1\n0,0\n0.1,0\n")       # six joints wanted: every run on it fails
        elif not os.path.exists(os.path.join(folder, name)):
            nod(os.path.join(folder, name))
    path = os.path.join(folder, "design.toml")
    with open(path, "w") as f:
        f.write(f"trajectories = {list(trajectories)!r}\n".replace("'", '"') + body)
    return path


GRID = """model = "static"
[parameters]
mass = [0.06, 0.09]
springs = ["horizontal", "zero"]
[module]
spool_radius = [0.004, 0.010]
"""


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def physics(table):
    return [{k: v for k, v in r.items() if k != "runtime_s"} for r in table]


def test_grid_rows_are_usrt_run_summaries(tmp_path):
    design = load_design(write_design(str(tmp_path), GRID))
    assert len(design.designs()) == 8
    table, skipped = sweep(design, str(tmp_path / "out"), workers=0)
    assert skipped == 0
    got = rows(tmp_path / "out" / "results.csv")
    assert [int(r["run"]) for r in got] == list(range(8))
    for r in got:
        p = usrt.Parameters()
        p.mass = np.full(6, float(r["mass"]))
        sol = usrt.run(str(tmp_path / "nod.csv"), model="static", params=p, springs=r["springs"])
        peak = max(v for v in sol.summary["peak_tension_N"].values() if v is not None)
        assert float(r["peak_tension_N"]) == peak
        assert float(r["peak_moment_Nm"]) == sol.summary["body_wrench"]["peak_moment_Nm"]
        assert float(r["tracking_error_rad"]) == sol.summary["angle_error_rad"]["max"]
        sol.module = usrt.run_trajectory.actuation_module(None, 2)
        for m in sol.module.motors:
            m.spool_radius = float(r["spool_radius"])
        try:
            sol.setpoints()
            reason = ""
        except SetpointLimitError as e:
            reason = str(e)
        assert r["reason"] == reason and r["feasible"] == ("false" if reason else "true")
    # the 4 mm spool turns its motors 2.5 times as fast as the 10 mm one: too fast for some designs
    assert {r["spool_radius"]: r["feasible"] for r in got if r["spool_radius"] == "0.01"} == {"0.01": "true"}
    assert any(r["feasible"] == "false" and "speed" in r["reason"] for r in got)


def test_a_motor_limit_makes_a_run_infeasible_with_the_reason(tmp_path):
    body = GRID.replace("spool_radius = [0.004, 0.010]", "spool_radius = [0.010]\ntorque_limit = [0.5, 0.001]")
    table, _ = sweep(load_design(write_design(str(tmp_path), body)), str(tmp_path / "out"), workers=0)
    got = rows(tmp_path / "out" / "results.csv")
    for r in got:
        sol_torque = float(r["peak_tension_N"]) * 0.010 / 10.0   # N m at the motor
        assert (r["feasible"] == "true") == (float(r["torque_limit"]) >= sol_torque), r
        if r["feasible"] == "false":
            assert "torque" in r["reason"] and "exceeds its limit 0.001" in r["reason"]


def test_random_sampling_is_seeded_and_within_the_ranges(tmp_path):
    body = """model = "kinematic"
sampling = "random"
samples = 5
seed = 3
[parameters]
mass = { min = 0.05, max = 0.1 }
k_cp = { min = 1.0, max = 10.0, log = true }
springs = ["horizontal", "vertical"]
"""
    design = load_design(write_design(str(tmp_path), body))
    a, b = design.designs(), load_design(design.path).designs()
    assert a == b and len(a) == 5
    for d in a:
        assert 0.05 <= d[("parameters", "mass")] <= 0.1 and 1.0 <= d[("parameters", "k_cp")] <= 10.0
    assert len({d[("parameters", "mass")] for d in a}) == 5


@pytest.mark.parametrize("body, message", [
    ('model = "static"\n[parameters]\nmas = [0.1]\n', "unknown field 'mas'; did you mean 'mass'"),
    ('model = "static"\n[parameters]\nspool_radius = [0.1]\n', "it is a field of [module]"),
    ('model = "static"\n[parameters]\nmass = { min = 0.1, max = 0.2 }\n', "needs sampling = \"random\""),
    ('model = "static"\n[parameters]\nmass = [-0.1]\n', "mass"),
    ('model = "static"\n[module]\nspool_radius = [0.0]\n', "spool_radius"),
    ('model = "fast"\n', "model 'fast'"),
    ('sampling = "random"\n', "samples"),
])
def test_bad_design_files_are_refused_with_exit_2(tmp_path, body, message):
    path = write_design(str(tmp_path), body)
    r = run_main(sweep_main, path, "--out", tmp_path / "out", "--workers", "0", "--quiet")
    assert r.returncode == 2 and message in r.stderr, r.stderr
    assert not (tmp_path / "out" / "results.csv").exists()


def test_a_failing_run_is_recorded_and_the_others_complete(tmp_path):
    path = write_design(str(tmp_path), GRID, trajectories=("nod.csv", "bad.csv"))
    r = run_main(sweep_main, path, "--out", tmp_path / "out", "--workers", "0", "--quiet")
    assert r.returncode == 1
    got = rows(tmp_path / "out" / "results.csv")
    assert len(got) == 16
    bad = [x for x in got if x["trajectory"] == "bad.csv"]
    good = [x for x in got if x["trajectory"] == "nod.csv"]
    assert all(x["status"] == "error" and "TrajectoryError: bad.csv:1: missing joint column" in x["error"] for x in bad)
    assert all(x["status"] == "ok" and x["error"] == "" for x in good)
    assert r.stderr.count("failed: TrajectoryError") == 8


def test_an_interrupted_sweep_keeps_its_rows_and_the_next_skips_them(tmp_path):
    design = load_design(write_design(str(tmp_path), GRID))
    out = str(tmp_path / "out")
    seen = []

    def stop_after_three(done, total):
        seen.append(done)
        if done == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(design, out, workers=0, progress=stop_after_three)
    kept = rows(os.path.join(out, "results.csv"))
    assert [int(r["run"]) for r in kept] == [0, 1, 2]
    ran = []
    table, skipped = sweep(design, out, workers=0, progress=lambda done, total: ran.append(total))
    assert skipped == 3 and ran == [5] * 5
    whole = rows(os.path.join(out, "results.csv"))
    assert len(whole) == 8 and whole[:3] == kept
    # the design file changed under the table: its rows are not this sweep's
    changed = load_design(write_design(str(tmp_path), GRID.replace("0.09]", "0.08]")))
    with pytest.raises(InputError, match="other settings or designs"):
        sweep(changed, out, workers=0)


def test_the_same_sweep_on_two_dask_workers_equals_the_serial_one_row_for_row(tmp_path, dask_scheduler):
    path = write_design(str(tmp_path), GRID.replace('"horizontal", ', ""), trajectories=("nod.csv", "bad.csv"))
    serial = run_main(sweep_main, path, "--out", tmp_path / "serial", "--workers", "0", "--quiet")
    dask = run_main(sweep_main, path, "--out", tmp_path / "dask", "--scheduler", dask_scheduler, "--quiet")
    assert serial.returncode == dask.returncode == 1
    a, b = rows(tmp_path / "serial" / "results.csv"), rows(tmp_path / "dask" / "results.csv")
    assert len(a) == 8 and physics(a) == physics(b)
    assert all(math.isfinite(float(r["runtime_s"])) for r in b if r["status"] == "ok")


def test_sigint_stops_usrt_sweep_keeping_its_rows_and_the_next_run_finishes_the_rest(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    # 96 runs: the signal must come while they run, not after the last (then nothing is left to stop)
    masses = ", ".join(f"{0.05 + 0.002 * i:.3f}" for i in range(24))
    path = write_design(str(tmp_path), GRID.replace("mass = [0.06, 0.09]", f"mass = [{masses}]"))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "usrt.design_sweep.cli", path, "--out", str(out), "--workers", "0", "--quiet"]
    child = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not ((out / "results.csv").exists() and
                                                   len(rows(out / "results.csv")) >= 1):
            time.sleep(0.05)
        child.send_signal(signal.SIGINT)
        _, err = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    kept = rows(out / "results.csv")
    assert child.returncode == 130 and "SIGINT: stopped; the finished rows are in" in err, err
    assert 1 <= len(kept) < 96
    r = run_main(sweep_main, path, "--out", out, "--workers", "0")
    assert r.returncode == 0 and f"96 runs ({len(kept)} already done)" in r.stdout
    assert rows(out / "results.csv")[:len(kept)] == kept


def test_a_parquet_table_holds_the_csvs_values_typed_and_resumes(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet", reason="pyarrow (the sweep extra) writes Parquet")
    path = write_design(str(tmp_path), GRID)
    a = run_main(sweep_main, path, "--out", tmp_path / "csv", "--workers", "0", "--quiet")
    assert a.returncode == 0, a.stderr
    want = rows(tmp_path / "csv" / "results.csv")
    design = load_design(path)
    out = tmp_path / "pq" / "results.parquet"

    def stop_after_three(done, total):
        if done == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(design, str(out), workers=0, progress=stop_after_three)
    assert [r["run"] for r in pq.read_table(out).to_pylist()] == [0, 1, 2]
    b = run_main(sweep_main, path, "--out", out, "--workers", "0")
    assert b.returncode == 0 and "8 runs (3 already done)" in b.stdout, b.stderr
    assert os.listdir(tmp_path / "pq") == ["results.parquet"]      # written whole: no temporaries left
    t = pq.read_table(out)
    assert t.column_names == list(want[0])
    types = {f.name: str(f.type) for f in t.schema}
    assert types["run"] == types["failed_samples"] == "int64" and types["feasible"] == "bool"
    assert types["mass"] == types["spool_radius"] == types["peak_tension_N"] == "double"
    assert types["springs"] == types["reason"] == "string"
    got = t.to_pylist()
    assert len(got) == 8
    for g, w in zip(got, want):
        for c in t.column_names:
            if c == "runtime_s":
                continue
            kind = types[c]
            expected = (w[c] if kind == "string" else w[c] == "true" if kind == "bool"
                        else int(w[c]) if kind == "int64" else float(w[c]))
            assert g[c] == expected or (kind == "double" and math.isnan(g[c]) and math.isnan(expected)), (c, g[c], w[c])


def test_a_parquet_table_without_pyarrow_is_refused_before_anything_runs(tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "pyarrow", None)      # import pyarrow now raises ImportError
    monkeypatch.setitem(sys.modules, "pyarrow.parquet", None)
    path = write_design(str(tmp_path), GRID)
    r = run_main(sweep_main, path, "--out", tmp_path / "out" / "results.parquet", "--workers", "0", "--quiet")
    assert r.returncode == 2 and "writing Parquet needs pyarrow: pip install 'usrt[sweep]'" in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()


def test_a_table_out_names_is_checked_before_anything_runs(tmp_path):
    path = write_design(str(tmp_path), GRID)
    (tmp_path / "t.csv").mkdir()
    (tmp_path / "plain").write_text("a file")
    for out, message in ((tmp_path / "t.csv", "is a folder; a table is a file (.csv, .parquet)"),
                         (tmp_path / "plain" / "r.csv", "exists and is not a folder")):
        r = run_main(sweep_main, path, "--out", out, "--workers", "0", "--quiet")
        assert r.returncode == 2 and message in r.stderr, r.stderr
    assert os.listdir(tmp_path / "t.csv") == []
