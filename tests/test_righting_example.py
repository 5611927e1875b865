"""examples/righting.py, the floating body's aerial righting: the body's turn comes from
the angular-momentum balance (zero about the system's centre of mass throughout, from the
outputs and the kinematics alone), the tilt is taken out, the body stops turning when the
tail stops, and the README reports what the example gives."""

import importlib.util
import os
import re

import numpy as np
import pytest

import usrt
from helpers import EXAMPLES, ROOT, run_main
from momentum import system


@pytest.fixture(scope="module")
def righting():
    spec = importlib.util.spec_from_file_location("righting", os.path.join(EXAMPLES, "righting.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def run(righting):
    return righting.righting()


def test_the_swing_rights_the_body_by_the_momentum_balance(righting, run):
    result, rpy, tilt = run
    tail, body = usrt.Tail(), righting.robot_body()
    H, spin = [], []
    for row in zip(result.q, result.v, result.body_orientation, result.body_velocity, result.body_angular_velocity):
        H.append(system(tail, body, *row)[3])
        # the tail's share alone, the body held still: the scale of what must cancel
        spin.append(system(tail, body, *row[:4], np.zeros(3))[3])
    H, spin = np.array(H), np.array(spin)
    assert np.nanmin(result.T) > -1e-6 and len(result.events) >= 4   # cables pull only, through their switches
    assert np.abs(spin).max() > 0.01                   # kg m^2/s: the tail swings hard
    assert np.abs(H).max() < 1e-4 * np.abs(spin).max()  # and the body takes it all
    assert rpy[0] == pytest.approx([45.0, 0.0, 0.0], abs=1e-9) and tilt[0] == pytest.approx(45.0)
    assert tilt[-1] < righting.RIGHTED and np.abs(rpy[-1, :2]).max() < righting.RIGHTED
    # the tail comes to rest over the hold (its cables track the still command), and the body with it
    omega = np.linalg.norm(result.body_angular_velocity, axis=1)
    assert omega[result.t > righting.SWING + 0.07].max() < 0.005 * omega.max()
    # the quaternion's angles are those of its rotation matrix
    R = usrt.BasePose(orientation=result.body_orientation[-1]).rotation
    np.testing.assert_allclose(usrt.BasePose(rpy=np.radians(rpy[-1])).rotation, R, atol=1e-12)


def test_the_readme_reports_what_the_example_gives(righting, run, tmp_path):
    result, rpy, tilt = run
    done = run_main(righting.main, "--plot", str(tmp_path / "righting.png"))
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "righting.png").stat().st_size > 10_000
    below = result.t[np.nonzero(tilt < righting.RIGHTED)[0][0]]
    assert f"tilt {tilt[-1]:.1f} deg" in done.stdout and f"from t = {below:.3f} s" in done.stdout
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as f:
        text = " ".join(f.read().split())
    claim = re.search(r"falls from 45 degrees to ([-\d.]+) degrees, in ([\d.]+) s\. It is below 5 degrees from "
                      r"t = ([\d.]+) s\. The end state is roll ([-\d.]+), pitch ([-\d.]+) and yaw ([-\d.]+) degrees", text)
    assert claim, "the README's righting figures"
    assert claim.groups() == (f"{tilt[-1]:.1f}", f"{righting.SWING:.2f}", f"{below:.3f}",
                              *(f"{x:.1f}" for x in rpy[-1]))
