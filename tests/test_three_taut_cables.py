"""All three cables of a segment taut, as the engine's switch fallback may hold them
(cpp/src/simulator.cpp, complementary_switch): the taut-set forms (mask, the engine's
tuples, the CSV text, the switches), a Solution's folder and its reading back, the
viewer's panel, and the shape feedback's cable step, whose three rows of one segment are
dependent (the rates of a segment's three cables are tied: J's three rows have rank 2)."""

import os

import numpy as np
import pytest

import usrt
from usrt import taut_sets
from usrt.control import ActuationModule
from usrt.control.shape_feedback import ShapeFeedback

from helpers import EXAMPLES, csv_rows

SWEEP = os.path.join(EXAMPLES, "sweep.csv")
THREE = (1, 2, 3)


def test_the_forms_carry_a_segment_of_three():
    sets = [((1, 2), (2, 3)), (THREE, (2, 3)), (THREE, THREE), ((2, 3), ())]
    mask = taut_sets.from_engine(sets, 2)
    assert mask[1, 0].all() and mask[2].all() and not mask[3, 1].any()
    assert taut_sets.to_engine(mask) == sets
    text = taut_sets.to_text(mask, [True] * 4)
    assert text.tolist() == [["12", "23"], ["123", "23"], ["123", "123"], ["23", "0"]]
    np.testing.assert_array_equal(taut_sets.from_text(text), mask)
    assert taut_sets.set_text(THREE) == "123"
    t = np.arange(4) * 0.1
    assert taut_sets.switches(t, mask, [True] * 4) == [
        {"t": t[1], "segment": 1, "from": "12", "to": "123"},
        {"t": t[2], "segment": 2, "from": "23", "to": "123"},
        {"t": t[3], "segment": 1, "from": "123", "to": "23"},
        {"t": t[3], "segment": 2, "from": "123", "to": "0"}]


@pytest.fixture(scope="module")
def three_in_segment_one(tmp_path_factory):
    """The static sweep with segment 1's three cables taut over samples 100..199, written
    to a folder: (solution, folder)."""
    sol = usrt.run(SWEEP, model="static")
    sol.taut[100:200, 0, :] = True
    folder = tmp_path_factory.mktemp("three") / "run"
    sol.write(str(folder))
    return sol, folder


def test_a_folder_holds_and_reads_back_three_taut_cables(three_in_segment_one):
    sol, folder = three_in_segment_one
    rows = csv_rows(folder / "solution.csv")
    assert {r["pair_1"] for r in rows[100:200]} == {"123"}
    assert "123" not in {r["pair_1"] for r in rows[:100] + rows[200:]}
    back = usrt.Solution.read(str(folder))
    np.testing.assert_array_equal(back.taut, sol.taut)
    assert all(sets[0] == THREE for sets in back.taut_sets[100:200])
    into = [w for w in back.pair_switches() if w["to"] == "123"]
    out = [w for w in back.pair_switches() if w["from"] == "123"]
    assert [(w["segment"], w["t"]) for w in into] == [(1, pytest.approx(sol.t[100]))]
    assert [(w["segment"], w["t"]) for w in out] == [(1, pytest.approx(sol.t[200]))]
    assert into[0]["from"] == rows[99]["pair_1"] and out[0]["to"] == rows[200]["pair_1"]


def test_the_viewer_panel_names_the_three(three_in_segment_one):
    pytest.importorskip("viser", reason="the viewer needs viser (pip install 'usrt[viewer]')")
    from usrt.viewer import panel
    from usrt.viewer.viewed_run import read_folder

    _, folder = three_in_segment_one
    run = read_folder(folder)
    assert "segment 1 **123**" in panel.sample_text(run, 150)
    assert "segment 1 **123**" not in panel.sample_text(run, 50)


def test_the_cable_step_with_three_taut_is_one_the_shape_can_make():
    """With segment 1's three cables taut the step's taut-cable changes are a motion of the
    shape (some dq has J_t dq = d_t), and it is the step the equilibrium's sensitivity with
    two of them (independent rows, a regular system solved here) takes to the same cables:
    the third cable follows, and the tip moves onto q_ref's to first order."""
    tail = usrt.Tail(usrt.Parameters())
    module = ActuationModule().validate()
    q = np.zeros(12)
    q[:6], q[6:] = np.radians(4.0), np.radians(10.0)
    q_ref = q.copy()
    q_ref[6:] += np.radians(0.5)
    T = np.full((3, 2), 5.0)
    taut = (THREE, (1, 2))
    fb = ShapeFeedback(tail, module, q[None], [taut])
    step = fb.cable_step(q, T, q_ref, taut)
    d = np.zeros(6)  # rows 3 k + j, by motor from the step
    for m, (j, k) in enumerate(fb._place):
        d[3 * k + j] = step[m]
    J = tail.cable_jacobian(q)
    assert np.linalg.matrix_rank(J[[0, 1, 2]], tol=1e-9) == 2  # the three rows of a segment are tied

    rows3 = [0, 1, 2, 3, 4]
    dq, *_ = np.linalg.lstsq(J[rows3], d[rows3], rcond=None)
    assert np.abs(J[rows3] @ dq - d[rows3]).max() < 1e-9 * np.abs(d).max()

    # the equilibrium's sensitivity with cables 1, 2 of segment 1 and 1, 2 of segment 2:
    # [K, -J_r^T; J_r, 0] [dq; dT] = [0; d_r]
    rows2 = [0, 1, 3, 4]
    K = tail.static_stiffness(q, T, None)
    A = np.block([[K, -J[rows2].T], [J[rows2], np.zeros((4, 4))]])
    dq2 = np.linalg.solve(A, np.concatenate([np.zeros(12), d[rows2]]))[:12]
    np.testing.assert_allclose(J[2] @ dq2, d[2], rtol=1e-6, atol=1e-12)  # cable 3 follows
    tip = lambda x: tail.kinematics(x)["disks"][-1]
    e = tip(q_ref) - tip(q)
    h = 1e-7
    P = np.column_stack([(tip(q + h * np.eye(12)[i]) - tip(q)) / h for i in range(12)])
    assert np.linalg.norm(P @ dq2 - e) < 0.01 * np.linalg.norm(e)
