"""Every CSV a run writes -- solution.csv, setpoints.csv, can_log.csv, plant.csv, in every
model, with and without the CAN run and the plant -- starts with the run's line (the
run id summary.json has) and a units row as long as its header; and every reader of
them reads those files, and the files of before, which had neither."""

import json
import os
import re

import numpy as np
import pytest

import usrt
from helpers import EXAMPLES, csv_comments, csv_rows
from usrt.cli import main

SWEEP = os.path.join(EXAMPLES, "sweep.csv")
RUNS = {
    "kinematic": ["--model", "kinematic"],
    "static, CAN": ["--model", "static", "--can", "--sim"],
    "dynamic, CAN, plant": ["--model", "dynamic", "--can", "--sim", "--plant"],
}


def expected_unit(column):
    """The unit of a column, from its name alone (the naming the README documents)."""
    rules = [(r"t|t_trajectory", "s"), (r"d?(phi|theta)\d+", None), (r"T\d_\d", "N"), (r"d\d_\d", "m"),
             (r"tip_[xyz]", "m"), (r"Fb_[xyz]", "N"), (r"Mb_[xyz]", "N m"), (r"angle_error", "rad"),
             (r".*_counts", "counts"), (r".*_velocity", "rad/s"), (r".*_torque|.*_Nm", "N m")]
    for pattern, unit in rules:
        if re.fullmatch(pattern, column):
            return unit if unit is not None else ("rad/s" if column.startswith("d") else "rad")
    return None  # text, a count of something, a label: no unit to derive


@pytest.fixture(scope="module", params=list(RUNS))
def run_folder(request, tmp_path_factory):
    folder = tmp_path_factory.mktemp("run") / "o"
    assert main(["--trajectory", SWEEP, *RUNS[request.param], "--out", str(folder), "--quiet"]) == 0
    return request.param, folder


def test_every_csv_of_a_run_carries_its_run_id_and_units(run_folder):
    which, folder = run_folder
    summary = json.loads((folder / "summary.json").read_text())
    csvs = sorted(n for n in os.listdir(folder) if n.endswith(".csv"))
    expected = {"solution.csv", "setpoints.csv"} | ({"can_log.csv"} if "CAN" in which else set()) | \
        ({"plant.csv"} if "plant" in which else set())
    assert set(csvs) == expected and set(csvs) <= set(summary["files"])
    for name in csvs:
        comments = csv_comments(folder / name)
        assert len(comments) == 2, name
        assert comments[0].startswith(f"usrt {usrt.__version__} run {summary['run_id']}: "), name
        assert comments[1].startswith("units: "), name
        units = comments[1].removeprefix("units: ").split(",")
        header = list(csv_rows(folder / name)[0])
        assert len(units) == len(header), name
        for column, unit in zip(header, units):
            if expected_unit(column) is not None:
                assert unit == expected_unit(column), (name, column)


def without_comments(folder, into):
    """A copy of the run folder as usrt wrote it before the run and units rows."""
    into.mkdir()
    for name in os.listdir(folder):
        text = (folder / name).read_text()
        if name.endswith(".csv"):
            text = "".join(line for line in text.splitlines(True) if not line.startswith("#"))
        (into / name).write_text(text)
    return into


def test_the_readers_read_the_files_with_and_without_the_run_and_units_rows(run_folder, tmp_path):
    from usrt.control.actuation_module import ActuationModule
    from usrt.control.shape_estimation import read_drive_reports
    from usrt.viewer.viewed_run import read_folder

    which, folder = run_folder
    old = without_comments(folder, tmp_path / "old")
    a, b = usrt.Solution.read(folder), usrt.Solution.read(old)
    for name in ("t", "q", "T", "delta", "tip", "angle_error"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert list(a.status) == list(b.status)
    solution_rows = csv_rows(folder / "solution.csv")
    np.testing.assert_array_equal(a.q[:, 0], [float(r["phi1"]) for r in solution_rows])
    va, vb = read_folder(folder), read_folder(old)
    if "plant" in which:
        plant_rows = csv_rows(folder / "plant.csv")
        np.testing.assert_array_equal(va.plant.q[:, 6], [float(r["theta1"]) for r in plant_rows if r["t_trajectory"]])
        np.testing.assert_array_equal(va.plant.q, vb.plant.q)
        np.testing.assert_array_equal(va.plant.T, vb.plant.T)
    if "CAN" not in which:
        assert va.can_log is None
        return
    log_rows = csv_rows(folder / "can_log.csv")
    m2 = [r for r in log_rows if r["motor"] == "m2"]
    np.testing.assert_array_equal(va.can_log.commanded[:, 1], [int(r["commanded_counts"]) for r in m2])
    np.testing.assert_array_equal(va.can_log.actual, vb.can_log.actual)
    assert va.can_log.offset == vb.can_log.offset is not None
    module = ActuationModule().validate()
    new, before = read_drive_reports(folder / "can_log.csv", module), read_drive_reports(old / "can_log.csv", module)
    assert len(new[0]) > 0
    for x, y in zip(new, before):
        np.testing.assert_array_equal(x, y)
    cycles = {}
    for r in log_rows:
        cycles.setdefault(r["cycle"], []).append(r)
    reported = [rows for rows in cycles.values() if all(r["phase"] in ("approach", "stream", "settle") and
                                                        r["actual_counts"] and r["torque_actual_Nm"] for r in rows)]
    np.testing.assert_array_equal(new[1][:, 1], [int(rows[1]["actual_counts"]) for rows in reported])
