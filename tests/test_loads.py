"""Loads: potentials, virtual work of the cables, the static Jacobian, and the
moment formulas of docs/model.md section 3 evaluated independently in NumPy."""

import numpy as np
import pytest

import usrt
from helpers import central_difference
from numpy_statics import NumpyTail


def only(load):
    """Default parameters with a single conservative load left on."""
    kw = {}
    if load != "gravity":
        kw["g"] = 0.0
    if load != "extension":
        kw["k_ex"] = [0.0] * 6
    else:
        kw["f_spg0"] = 1.5
    if load != "compression":
        kw["k_cp"] = [0.0] * 6
    if load != "stop":
        kw["k0"] = 0.0
    return usrt.Parameters(**kw)


@pytest.mark.parametrize("load", ["gravity", "extension", "compression", "stop"])
def test_rows_are_minus_the_gradient_of_the_potential(load, rng):
    t = usrt.Tail(only(load))
    spread = 1.0 if load == "stop" else 0.5  # the stop needs bends past 35 deg
    for _ in range(15):
        q = rng.uniform(-spread, spread, 12)
        rows = t.gravity_forces(q) + t.spring_forces(q)
        grad = central_difference(lambda x: np.array([t.potential_energy(x)]), q, h=1e-7)[0]
        np.testing.assert_allclose(rows, -grad, atol=1e-8 * max(1.0, abs(grad).max()))
        assert abs(rows).max() > 1e-6


def test_the_stop_engages_only_beyond_beta_lim():
    t = usrt.Tail(only("stop"))
    q = np.zeros(12)
    q[2] = np.radians(34.9)
    assert abs(t.spring_forces(q)).max() == 0.0
    q[2] = np.radians(36.0)
    f = t.spring_forces(q)
    assert f[2] == pytest.approx(-50.0 * np.radians(1.0), rel=1e-12)  # -k0 (beta - beta_lim)


def test_compression_spring_is_smooth_through_straight():
    """beta / sin(beta) is a series below sin^2(beta) = 1e-6 and the closed form above: at
    points a relative 1e-9 either side of that switch, and down to the straight pose, the
    moment is the closed form -k_cp (beta / sin beta) sin(beta) grad(beta) to rounding, and
    the stiffness does not jump (it changes by O(beta^2) over the whole range)."""
    t = usrt.Tail(only("compression"))
    k = t.params.k_cp[1]

    def sin2(a):  # joint 2 bent by phi = a, theta = a / 2, as the engine forms sin^2(beta)
        return np.sin(0.5 * a) ** 2 + (np.sin(a) * np.cos(0.5 * a)) ** 2

    lo, hi = 1e-4, 1e-2
    for _ in range(200):  # the switch, by bisection
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if sin2(mid) < 1e-6 else (lo, mid)
    below, above = lo * (1 - 1e-9), hi * (1 + 1e-9)
    assert sin2(below) < 1e-6 <= sin2(above)
    stiffness = {}
    for a in [0.0, 1e-9, 1e-4, below, above, 1e-2]:
        q = np.zeros(12)
        q[1], q[7] = a, 0.5 * a
        sin_grad = np.array([np.sin(a) * np.cos(0.5 * a), np.cos(a) * np.sin(0.5 * a)])
        s = np.sqrt(sin2(a))
        ratio = np.arctan2(s, np.cos(a) * np.cos(0.5 * a)) / s if s > 0 else 1.0
        f = t.spring_forces(q)
        np.testing.assert_allclose(f[[1, 7]], -k * ratio * sin_grad, rtol=1e-14, atol=1e-300)
        stiffness[a] = K = t.static_stiffness(q, np.zeros((3, 2)))
        assert K[1, 1] == pytest.approx(-k, rel=2e-4) and np.isfinite(K).all()
    np.testing.assert_allclose(stiffness[below], stiffness[above], rtol=0, atol=1e-12 * k)


def test_cable_rows_per_unit_tension_are_minus_j_transpose(tail, rng):
    for _ in range(10):
        q = rng.uniform(-0.5, 0.5, 12)
        J = tail.cable_jacobian(q)
        for row in range(6):
            T = np.zeros((3, 2))
            T[row % 3, row // 3] = 1.0
            np.testing.assert_allclose(tail.cable_forces(q, T), -J[row], atol=1e-15)


def test_damping_rows(tail, rng):
    q, qd = rng.uniform(-0.3, 0.3, 12), rng.uniform(-2, 2, 12)
    c = 0.1
    expected = np.concatenate([-c * qd[:6], -c * np.cos(q[:6]) ** 2 * qd[6:]])
    np.testing.assert_allclose(tail.damping_forces(q, qd), expected, atol=1e-15)
    # dissipative: the damping power is never positive
    assert tail.damping_forces(q, qd) @ qd <= 0


def test_static_stiffness_matches_finite_differences(rng):
    t = usrt.Tail(usrt.Parameters(f_spg0=0.7))
    for _ in range(10):
        q = rng.uniform(-0.8, 0.8, 12)
        T = rng.uniform(0, 5, (3, 2))
        K = t.static_stiffness(q, T)
        Kfd = central_difference(lambda x: t.static_forces(x, T), q)
        np.testing.assert_allclose(K, Kfd, atol=1e-7 * max(1.0, abs(Kfd).max()))


def test_static_rows_equal_the_moment_formulas(rng):
    p = usrt.Parameters(f_spg0=0.4)
    t, ref = usrt.Tail(p), NumpyTail(p)
    for _ in range(10):
        q = rng.uniform(-0.8, 0.8, 12)
        T = rng.uniform(0, 5, (3, 2))
        np.testing.assert_allclose(t.static_forces(q, T), ref.static_rows(q, T), atol=1e-13)
        np.testing.assert_allclose(t.cable_displacements(q), ref.delta(q), atol=1e-15)
