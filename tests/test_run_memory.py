"""A long run holds its result once (issue 21 item 17): the peak resident memory a
dynamic ``usrt-run`` adds to an interpreter that has everything imported stays near the
bytes of the arrays its Solution and setpoints hold -- not the engine's result and a
NumPy copy of it, nor a Python tuple of taut sets per sample. Measured in a fresh
process, whose peak is then the run's."""

import json
import os
import subprocess
import sys

import pytest

from cli_scale import trajectory
from helpers import EXAMPLES

ROWS = 30_000
# the run's peak over the arrays: the trajectory read (its samples and the engine's spline
# of them, while the result fills) and a chunk of text being written
BOUND = 1.6

CHILD = r"""
import json, os, resource, sys
import numpy as np
import usrt.cli as cli

trajectory, warm, out = sys.argv[1:4]
solved = []
solve = cli.solve
cli.solve = lambda *args: solved.append(solve(*args)) or solved[-1]  # (the Solution, to count its arrays)
# a short run first: whatever the command imports or allocates once is then in the baseline
assert cli.main(["--trajectory", warm, "--model", "dynamic", "--out", out + "-warm", "--quiet"]) == 0
solved.clear()
baseline = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
code = cli.main(["--trajectory", trajectory, "--model", "dynamic", "--out", out, "--quiet"])
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
solution = solved[0][0]
arrays = [v for v in vars(solution).values() if isinstance(v, np.ndarray)]
sp = solution.setpoints()
arrays += [sp.t, sp.position, sp.velocity, sp.torque]
print(json.dumps({"code": code, "growth": peak - baseline, "arrays": sum(a.nbytes for a in arrays),
                  "rows": len(solution)}))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="ru_maxrss in kilobytes is Linux's")
def test_a_long_dynamic_run_peaks_near_its_arrays(tmp_path):
    trajectory(tmp_path / "long.csv", ROWS)
    p = subprocess.run([sys.executable, "-c", CHILD, str(tmp_path / "long.csv"), os.path.join(EXAMPLES, "sweep.csv"),
                        str(tmp_path / "out")], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    m = json.loads(p.stdout)
    assert m["code"] == 0 and m["rows"] == ROWS
    mib = {k: round(m[k] / 2**20, 1) for k in ("growth", "arrays")}
    assert m["growth"] <= BOUND * m["arrays"], mib
