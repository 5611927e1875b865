"""Static model: residuals checked independently, non-negative tensions, slack cables
unstretched, the reference sweep's switching, failures reported as failures."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import usrt
from helpers import sweep_q
from numpy_statics import NumpyTail

SLACK = 1e-6


def check_physical(tail, delta_des, q, T, taut, tol=1e-10):
    """Independent residual: static rows and each cable's complementarity."""
    assert abs(tail.static_forces(q, T)).max() < tol
    delta = tail.cable_displacements(q)
    for k, cables in enumerate(taut):
        for j in range(3):
            if j + 1 in cables:
                assert abs(delta[j, k] - delta_des[j, k]) < tol
                assert T[j, k] >= -1e-9
            else:
                assert T[j, k] == 0.0
                if len(cables) < 2:  # a pair's follower is paid out to the shape
                    assert delta[j, k] <= delta_des[j, k] + SLACK


@pytest.fixture(scope="module")
def sweep():
    tail = usrt.Tail()
    t, q = sweep_q()
    seq = np.array([tail.cable_displacements(x) for x in q])
    return tail, t, seq, tail.static_trajectory(seq)


def test_reference_sweep_solves_every_step(sweep):
    tail, t, seq, sol = sweep
    assert sol.failed_steps == 0 and sol.converged.all()
    assert (sol.residual < 1e-10).all()
    for s in range(0, len(t), 10):
        check_physical(tail, seq[s], sol.q[s], sol.T[s], sol.taut[s])


def test_reference_sweep_switches_pairs_in_segment_two(sweep):
    _, t, _, sol = sweep
    assert all(sets[0] == (2, 3) for sets in sol.taut)  # segment 1 hangs on the upper pair throughout
    seg2 = [sets[1] for sets in sol.taut]
    order = [seg2[0]] + [b for a, b in zip(seg2[:-1], seg2[1:]) if a != b]
    assert order == [(1, 2), (2, 3), (1, 3)]  # docs/model.md section 7
    upper = np.array([cables == (2, 3) for cables in seg2])
    first = t[np.argmax(upper)]
    last = t[len(t) - 1 - np.argmax(upper[::-1])]
    assert first < 0.25 < last
    assert abs((first + last) / 2 - 0.25) <= 0.0015  # symmetric about mid-sweep


def test_reference_sweep_tensions_are_mirror_symmetric(sweep):
    # theta -> -theta mirrors y: cable 1 keeps its tension, cables 2 and 3 swap
    _, t, _, sol = sweep
    T, Tm = sol.T, sol.T[::-1]
    upper = np.array([sets[1] == (2, 3) for sets in sol.taut])
    same = ~upper | upper[::-1]
    np.testing.assert_allclose(T[same][:, 0], Tm[same][:, 0], atol=1e-6)
    np.testing.assert_allclose(T[same][:, 1], Tm[same][:, 2], atol=1e-6)


def test_sweep_agrees_with_the_numpy_scipy_model(sweep):
    tail, _, seq, sol = sweep
    ref = NumpyTail(tail.params)
    for s in [1, 100, 240, 260, 400, 500]:
        q, T, ok, res = ref.solve_fixed(seq[s], sol.taut[s], sol.q[s - 1], sol.T[s - 1])
        assert ok and res < 1e-9
        np.testing.assert_allclose(q, sol.q[s], atol=1e-8)
        np.testing.assert_allclose(T, sol.T[s], atol=1e-6)


def test_pitching_down_hangs_segment_two_on_the_bottom_cable(tail):
    q = np.zeros(12)
    q[:6] = np.radians(-10.0)
    d = tail.cable_displacements(q)
    r = tail.solve_static(d)
    assert r.converged and r.physical and r.taut[1] == (1,)
    check_physical(tail, d, r.q, r.T, r.taut)
    for pair in ((1, 2), (1, 3), (2, 3)):  # every pair would need a pushing cable
        p = tail.solve_static(d, q0=r.q, T0=r.T, taut=(r.taut[0], pair))
        assert not (p.converged and p.physical)


def test_unconverged_solves_return_nan_and_say_so(tail):
    tail.static_options = usrt.StaticOptions(max_iterations=1)
    r = tail.solve_static(tail.cable_displacements(np.full(12, 0.3)))
    assert not r.converged and r.status != "converged"
    assert r.residual > 1e-10 and "did not converge" in r.message
    assert np.isnan(r.q).all() and np.isnan(r.T).all()

    tail.static_options = usrt.StaticOptions()
    impossible = np.zeros((3, 2))
    impossible[:, 1] = -0.30  # shorter than the segment is long
    r = tail.solve_static(impossible)
    assert not r.converged and np.isnan(r.q).all()
    sol = tail.static_trajectory(np.stack([np.zeros((3, 2)), impossible, np.zeros((3, 2))]))
    assert list(sol.converged) == [True, False, True] and sol.failed_steps == 1
    assert np.isnan(sol.q[1]).all() and sol.taut[1] is None and sol.taut[0] is not None
    # as a mask: the converged steps' tuples, no cable on the failed one
    assert sol.taut_mask.shape == (3, 2, 3) and sol.taut_mask.dtype == bool
    for s in (0, 2):
        assert [tuple(j + 1 for j in range(3) if sol.taut_mask[s, k, j]) for k in range(2)] == list(sol.taut[s])
    assert not sol.taut_mask[1].any()


def test_fixed_pairs_report_whether_they_are_physical(tail):
    q = np.zeros(12)
    q[6:] = np.radians(15.0)
    d = tail.cable_displacements(q)
    good = tail.solve_static(d, taut=((2, 3), (1, 2)))
    assert good.converged and good.physical and good.taut == ((2, 3), (1, 2))
    bad = tail.solve_static(d, taut=((2, 3), (1, 3)), q0=good.q)
    assert bad.converged and not bad.physical and bad.T.min() < 0


def test_unloaded_and_zero_actuation(tail):
    r = tail.solve_unloaded()
    assert r.converged and r.taut == ()
    assert abs(tail.static_forces(r.q, np.zeros((3, 2)))).max() < 1e-10
    np.testing.assert_allclose(r.q[6:], 0.0, atol=1e-12)  # no yaw load


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.floats(-0.35, 0.35), min_size=12, max_size=12))
def test_random_reachable_configurations_solve(angles):
    """delta(q) of any configuration within the stops is a reachable command."""
    tail = usrt.Tail()
    q = np.asarray(angles)
    beta = np.arccos(np.cos(q[:6]) * np.cos(q[6:]))
    q = q * np.minimum(1.0, np.radians(30.0) / np.maximum(beta, 1e-12))[np.r_[0:6, 0:6]]
    d = tail.cable_displacements(q)
    r = tail.solve_static(d)
    assert r.converged, r.message
    assert r.residual < 1e-10
    check_physical(tail, d, r.q, r.T, r.taut)
