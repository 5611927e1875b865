"""An output folder holds one whole run: replaced whole, never mixed, never half written;
and every output path usrt-run cannot use is refused before anything is computed."""

import json
import os
import signal
import time

import numpy as np
import pytest

import usrt
from helpers import EXAMPLES, csv_comments
from usrt import atomic_files
from usrt.cli import main

SWEEP = os.path.join(EXAMPLES, "sweep.csv")


def usrt_run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def failing_trajectory(path):
    """Three samples the static model cannot solve: each segment held on cables 1 and 2,
    where the tail's weight needs cable 3 too (a taut cable would have to push)."""
    tail = usrt.Tail()
    q = np.zeros(12)
    q[6:] = np.radians(12.0)
    d = tail.cable_displacements(q)
    ok = tail.cable_displacements(np.zeros(12))
    lines = ["t,d1_1,d2_1,d1_2,d2_2"]
    for t, x in ((0.0, ok), (0.01, ok), (0.02, d)):
        lines.append(f"{t}," + ",".join(repr(float(v)) for v in (x[0, 0], x[1, 0], x[0, 1], x[1, 1])))
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_a_failed_run_replaces_a_good_one_whole(tmp_path, capsys):
    out = tmp_path / "out"
    assert usrt_run(capsys, "--trajectory", SWEEP, "--out", str(out), "--plot")[0] == 0
    assert (out / "setpoints.csv").exists() and (out / "snapshots.png").exists()
    code, stdout, err = usrt_run(capsys, "--trajectory", failing_trajectory(tmp_path / "bad.csv"), "--out", str(out))
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["failed_samples"] == 3
    # nothing of the first run is left, and the summary lists exactly what is there
    assert sorted(os.listdir(out)) == summary["files"] == ["solution.csv", "summary.json"]
    assert "setpoints.csv not written" in err and "setpoints.csv" not in stdout
    run_id = summary["run_id"]
    assert run_id in csv_comments(out / "solution.csv")[0]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_run_stopped_while_writing_leaves_the_previous_one(tmp_path, capsys, monkeypatch, signum):
    """Ctrl-C or SIGTERM halfway through the writing (here while drawing the figures)
    leaves the earlier run as it was and no staging folder; exit 128 + the signal."""
    out = tmp_path / "out"
    assert usrt_run(capsys, "--trajectory", SWEEP, "--out", str(out))[0] == 0
    before = {n: (out / n).read_bytes() for n in os.listdir(out)}
    from usrt import plots

    def stopped(*a, **k):
        os.kill(os.getpid(), signum)
        time.sleep(5)  # the handler interrupts this

    monkeypatch.setattr(plots, "time_histories", stopped)
    code, stdout, err = usrt_run(capsys, "--trajectory", SWEEP, "--out", str(out), "--plot")
    assert code == 128 + signum and stdout == ""
    assert err == f"usrt-run: {signal.Signals(signum).name}: stopped; the output folder is as it was\n"
    assert {n: (out / n).read_bytes() for n in os.listdir(out)} == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # put back


@pytest.mark.parametrize("exchange", [True, False])
def test_a_later_run_replaces_the_folder_either_way(tmp_path, capsys, monkeypatch, exchange):
    """One exchange of the two folders where the kernel has it, else two renames."""
    out = tmp_path / "out"
    assert usrt_run(capsys, "--trajectory", SWEEP, "--out", str(out))[0] == 0
    first = json.loads((out / "summary.json").read_text())["run_id"]
    if not exchange:
        monkeypatch.setattr(atomic_files, "_exchange", lambda a, b: False)
    code, _, err = usrt_run(capsys, "--trajectory", failing_trajectory(tmp_path / "bad.csv"), "--out", str(out))
    assert code == 1, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["run_id"] != first and sorted(os.listdir(out)) == ["solution.csv", "summary.json"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_bad_output_paths_are_refused_up_front(tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    cases = [
        (a_file, "is a file, not a folder"),
        (a_file / "out", f"{a_file} is a file, not a folder"),
        ("/proc/usrt-out", "cannot write in /proc"),
        (foreign, "holds 'notes.txt': not a usrt-run output folder"),
        (".", "is (or holds) the current folder"),
    ]
    for out, words in cases:
        code, _, err = usrt_run(capsys, "--trajectory", SWEEP, "--out", str(out))
        assert code == 2 and words in err, (out, err)
        assert "Traceback" not in err
    assert (foreign / "notes.txt").read_text() == "keep me" and a_file.read_text() == "x"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into any folder whatever its mode")
def test_an_unwritable_folder_is_refused(tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    code, _, err = usrt_run(capsys, "--trajectory", SWEEP, "--out", str(locked / "out"))
    assert code == 2 and "cannot write in" in err


@pytest.mark.parametrize("name, words", [("tail.mp4", "only GIF animations are written"),
                                         ("a_folder", "is a folder; name a .gif file"),
                                         ("missing/tail.gif", "does not exist")])
def test_bad_animation_paths_are_refused_before_anything_is_written(name, words, tmp_path, capsys):
    (tmp_path / "a_folder").mkdir()
    out = tmp_path / "out"
    code, _, err = usrt_run(capsys, "--trajectory", SWEEP, "--out", str(out), "--animate", str(tmp_path / name))
    assert code == 2 and words in err
    assert not out.exists()


def test_an_animation_inside_the_output_folder_is_part_of_the_run(tmp_path, capsys):
    out = tmp_path / "out"
    code, _, err = usrt_run(capsys, "--trajectory", SWEEP, "--out", str(out), "--animate", str(out / "tail.gif"),
                            "--fps", "4")
    assert code == 0, err
    assert "tail.gif" in json.loads((out / "summary.json").read_text())["files"]


def test_a_link_to_the_output_folder_stays_a_link(tmp_path, capsys):
    real = tmp_path / "real"
    link = tmp_path / "link"
    assert usrt_run(capsys, "--trajectory", SWEEP, "--out", str(real), "--model", "kinematic")[0] == 0
    link.symlink_to(real)
    (real / ".solution.csv.x1y2.tmp").write_text("left by a killed run")
    assert usrt_run(capsys, "--trajectory", SWEEP, "--out", str(link))[0] == 0
    assert link.is_symlink() and json.loads((real / "summary.json").read_text())["model"] == "static"
    assert not (real / ".solution.csv.x1y2.tmp").exists()
