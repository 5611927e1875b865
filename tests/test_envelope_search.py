"""The envelope's amplitude search: on any feasibility pattern its limit is feasible and the
amplitude above it is not, the scan points below the limit are feasible, a monotone pattern
gives the true limit, and a larger amplitude found feasible (feasibility not monotone) is
reported -- in the row and on stderr -- instead of being dropped; and the envelope's table
as Parquet holds the CSV's values."""

import csv
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import usrt
from usrt.capability import envelope_search, motor_limits, sinusoid
from usrt.capability.cli import main as envelope_main
from usrt.capability.envelope_search import largest_feasible

from helpers import run_main


def counted(pattern):
    calls = []

    def feasible(i):
        calls.append(i)
        return pattern[i]

    return feasible, calls


@settings(max_examples=300, deadline=None)
@given(st.lists(st.booleans(), min_size=1, max_size=40), st.one_of(st.none(), st.integers(1, 10)))
def test_the_limit_is_feasible_and_the_next_amplitude_is_not_on_any_pattern(pattern, step):
    feasible, calls = counted(pattern)
    s = largest_feasible(len(pattern), feasible, step)
    n = len(pattern)
    assert len(calls) == len(set(calls)) == len(s.tried)          # each amplitude simulated once at most
    assert all(s.tried[i] == pattern[i] for i in s.tried)
    assert s.breaks == s.limit + 1
    assert s.limit == -1 or (s.tried.get(s.limit) is True)
    assert s.breaks == n or s.tried.get(s.breaks) is False
    stride = step or max(1, int(round(math.sqrt(n))))
    scan = set(range(stride - 1, n, stride)) | {n - 1}
    assert scan <= set(s.tried)                                     # the whole list is scanned
    assert all(pattern[i] for i in scan if i < s.breaks)
    assert s.feasible_above == sorted(i for i in s.tried if i > s.breaks and pattern[i])
    if any(pattern[i] for i in scan if i > s.breaks):
        assert s.feasible_above                                     # a feasible scan point above: reported
    # feasibility monotone (feasible up to some amplitude, then not): the exact limit, nothing above
    k = next((i for i, f in enumerate(pattern) if not f), n)
    if not any(pattern[k:]):
        assert (s.limit, s.feasible_above) == (k - 1, [])
        assert len(calls) <= len(scan) + math.ceil(math.log2(stride)) if stride > 1 else len(calls) == len(scan)


def test_a_feasible_amplitude_past_the_first_infeasible_one_is_found():
    # feasible to 10 deg, infeasible 12-20, feasible again 22-26 (a resonance passed), then not
    amplitudes = list(range(2, 34, 2))
    pattern = [a <= 10 or 22 <= a <= 26 for a in amplitudes]
    feasible, calls = counted(pattern)
    s = largest_feasible(len(pattern), feasible)
    assert amplitudes[s.limit] == 10 and amplitudes[s.breaks] == 12
    assert [amplitudes[i] for i in s.feasible_above] == [24]      # the scan (8, 16, 24, 32 deg) saw it
    assert sorted(amplitudes[i] for i in calls) == [8, 10, 12, 16, 24, 32]


def fake_run(stop_fraction):
    """A simulate() stand-in: every constraint at a quarter of its limit but the stop's."""
    usage = {c: {"fraction": 0.25, "where": "m1", "value": 0.25, "limit": 1.0, "unit": "u"}
             for c in motor_limits.CONSTRAINTS}
    usage["stop"] = {"where": "joint 1", "limit": 1.0, "unit": "rad"}

    def simulate(tail, module, f, d, amplitude, cycles, options, motion):
        a = math.degrees(amplitude)
        u = {c: dict(v) for c, v in usage.items()}
        u["stop"]["fraction"] = u["stop"]["value"] = stop_fraction(a)
        z = np.zeros((2, 6))
        return sinusoid.SinusoidRun(t=np.zeros(2), body_wrench=z, tip=np.zeros((2, 3)), usage=u, peak_moment=a / 10,
                                    rms_moment=a / 20, peak_total_moment=a / 5, tip_amplitude=a / 100,
                                    cable_amplitude=a / 1000)

    return simulate


NON_MONOTONE = fake_run(lambda a: 0.5 if a <= 10 or 22 <= a <= 26 else 1.2)


def test_an_envelope_cell_reports_where_feasibility_is_not_monotone(monkeypatch):
    monkeypatch.setattr(sinusoid, "simulate", NON_MONOTONE)
    env = usrt.envelope(frequencies=[1.0], directions=[0.0], amplitudes=np.radians(np.arange(2.0, 34.0, 2.0)))
    row, = env.rows
    assert row["amplitude_deg"] == pytest.approx(10.0) and row["peak_moment_Nm"] == pytest.approx(1.0)
    assert row["limiting"] == "stop" and row["limiting_detail"].startswith("at 12 deg: joint 1")
    assert row["feasible_above_deg"] == "24" and row["simulations"] == 6


def test_usrt_envelope_says_so_on_stderr_and_in_its_table(monkeypatch, tmp_path):
    monkeypatch.setattr(sinusoid, "simulate", NON_MONOTONE)
    r = run_main(envelope_main, "--frequencies", "1", "--directions-deg", "0", "--amplitudes-deg", "2:32:2",
                 "--workers", "0", "--out", tmp_path / "env", "--quiet")
    assert r.returncode == 0, r.stderr
    assert "feasible again at 24 deg, above the limit found (10 deg): feasibility is not monotone" in r.stderr
    with open(tmp_path / "env" / "envelope.csv", newline="") as f:
        row, = csv.DictReader(f)
    assert row["feasible_above_deg"] == "24" and float(row["amplitude_deg"]) == pytest.approx(10.0)


def test_the_envelope_as_parquet_holds_the_csvs_values_and_resumes(monkeypatch, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet", reason="pyarrow (the sweep extra) writes Parquet")
    monkeypatch.setattr(sinusoid, "simulate", fake_run(lambda a: a / 9.0))
    args = ["--frequencies", "1,2", "--directions-deg", "0,90", "--amplitudes-deg", "2:12:2", "--workers", "0",
            "--quiet"]
    a = run_main(envelope_main, *args, "--out", tmp_path / "csv")
    b = run_main(envelope_main, *args, "--out", tmp_path / "pq" / "cells.parquet")
    assert a.returncode == b.returncode == 0, b.stderr
    assert sorted(p.name for p in (tmp_path / "pq").iterdir()) == ["cells.json", "cells.parquet"]  # no temporaries
    with open(tmp_path / "csv" / "envelope.csv", newline="") as f:
        want = list(csv.DictReader(f))
    t = pq.read_table(tmp_path / "pq" / "cells.parquet")
    assert t.column_names == envelope_search.COLUMNS == list(want[0])
    types = {f.name: str(f.type) for f in t.schema}
    assert types["cell"] == types["simulations"] == "int64" and types["limiting"] == "string"
    assert types["amplitude_deg"] == types["torque_use"] == "double"
    got = t.to_pylist()
    assert len(got) == 4
    for g, w in zip(got, want):
        for c in t.column_names:
            if types[c] == "string":
                assert g[c] == w[c], c
            else:
                assert g[c] == float(w[c]) or (math.isnan(g[c]) and w[c] == "nan"), c
    assert [g["amplitude_deg"] for g in got] == pytest.approx([8.0] * 4)   # the stop at 9 deg
    before = (tmp_path / "pq" / "cells.parquet").read_bytes()
    monkeypatch.setattr(sinusoid, "simulate", None)                 # resumed: nothing is simulated again
    again = run_main(envelope_main, *args, "--out", tmp_path / "pq" / "cells.parquet")
    assert again.returncode == 0, again.stderr
    assert pq.read_table(tmp_path / "pq" / "cells.parquet").to_pylist() == got
    assert (tmp_path / "pq" / "cells.parquet").read_bytes() == before
