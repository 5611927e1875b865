"""Zero-actuation springs (MODEL.md section 6): the unactuated tail rests straight."""

import numpy as np
import pytest

import usrt
from numpy_statics import NumpyTail


def test_zero_actuation_makes_straight_the_unloaded_equilibrium():
    p = usrt.Parameters()
    p.k_ex = usrt.springs.zero_actuation(p)
    tail = usrt.Tail(p)
    assert abs(tail.static_forces(np.zeros(12), np.zeros((3, 2)))).max() < 1e-12
    r = tail.solve_unloaded(q0=np.full(12, 0.05))
    assert r.converged and abs(r.q).max() < 1e-9
    assert abs(tail.static_forces(r.q, np.zeros((3, 2)))).max() < 1e-9


def test_zero_actuation_matches_the_moment_formulas():
    # the pitch rows at q = 0 are affine in each joint's own k: solve them in NumPy
    p = usrt.Parameters(f_spg0=0.3, mass=[0.08, 0.07, 0.075, 0.06, 0.05, 0.04])
    zero = NumpyTail(usrt.Parameters(f_spg0=0.3, mass=p.mass, k_ex=[0.0] * 6)).static_rows(np.zeros(12), np.zeros((3, 2)))
    unit = NumpyTail(usrt.Parameters(f_spg0=0.3, mass=p.mass, k_ex=[1.0] * 6)).static_rows(np.zeros(12), np.zeros((3, 2)))
    expected = -zero[:6] / (unit[:6] - zero[:6])
    np.testing.assert_allclose(usrt.springs.zero_actuation(p), expected, rtol=1e-12)
    # the tip spring carries one link, the root spring all six: stiffer towards the root
    assert np.all(np.diff(expected) < 0)


def test_zero_actuation_refuses_a_spring_without_extension():
    L = np.hypot(0.010, 0.065)  # anchor distance at q = 0 for the spec's p1, p2
    with pytest.raises(ValueError, match="joint 1 has no pitch lever or no extension"):
        usrt.springs.zero_actuation(usrt.Parameters(l_spg0=L))
