"""Zero-actuation springs (docs/model.md section 6): the unactuated tail rests straight."""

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


# --- optimisations -----------------------------------------------------------------

from usrt.springs import SpringDesignError, _Objective, _coefficients, design, quadrature  # noqa: E402


def sweep_q(params, method, sigma):
    n, b = params.n_links, params.beta_lim
    q = np.zeros((len(sigma), 2 * n))
    if method == "vertical":
        q[:, :n] = (-b + 2 * b * sigma)[:, None]
    else:
        q[:, n:] = (b * sigma)[:, None]
    return q


def reference_tensions(params, method, k, sigma):
    """Subsegment tensions from the NumPy moment model: each joint balanced by its two cables."""
    p = usrt.Parameters(**dict(params.to_dict(), k_ex=list(k)))
    ref, tail = NumpyTail(p), usrt.Tail(p)
    out = []
    for q in sweep_q(p, method, sigma):
        rows = ref.static_rows(q, np.zeros((3, 2)))
        J = tail.cable_jacobian(q)
        T = []
        for i in range(6):
            r = 0 if i < 3 else 3
            if method == "vertical":  # cables 2 and 3 share: pitch row only
                m = -(J[r + 1, i] + J[r + 2, i]) / 2
                T.append([-rows[i] / m])
            else:
                A = -np.array([[J[r, i], J[r + 1, i]], [J[r, 6 + i], J[r + 1, 6 + i]]])
                T.append(np.linalg.solve(A, -rows[[i, 6 + i]]))
        out.append(T)
    return np.array(out)  # (points, 6, cables)


@pytest.mark.parametrize("method", ["vertical", "horizontal"])
def test_tension_profiles_and_measures_match_the_moment_model(method):
    p = usrt.Parameters()
    d = design(p, method, constrained=True, points=21)
    ref = reference_tensions(p, method, d.k, d.sigma)
    for x, cable in enumerate(d.tensions):
        np.testing.assert_allclose(d.tensions[cable], ref[:, :, x], atol=1e-9)
    sigma, w = quadrature(21)
    for seg in d.segments:
        T = ref[:, [j - 1 for j in seg.joints]]
        for x, cable in enumerate(seg.magnitude):
            Tx = T[:, :, x]
            mag = np.sqrt(np.sum(w[:, None] * Tx**2) / 3)
            diffs = [(1, 0), (2, 1), (2, 0)]
            dif = np.sqrt(sum(np.sum(w * (Tx[:, i] - Tx[:, j]) ** 2) for i, j in diffs) / 3)
            assert seg.magnitude[cable] == pytest.approx(mag, rel=1e-9)
            assert seg.difference[cable] == pytest.approx(dif, rel=1e-9)


@pytest.mark.parametrize("method", ["vertical", "horizontal"])
def test_objective_gradient_matches_finite_differences(method, rng):
    p = usrt.Parameters()
    sigma, wq = quadrature()
    a, b, cables = _coefficients(usrt.Tail(p), method, sigma)
    weights = rng.uniform(0.2, 2.0, (len(cables), 2))
    obj = _Objective(a[:, :3], b[:, :3], wq, weights)
    for _ in range(5):
        k = rng.uniform(-500, 1500, 3)
        f, g = obj.value_and_gradient(k)
        h = 1e-3
        fd = [(obj.value_and_gradient(k + h * e)[0] - obj.value_and_gradient(k - h * e)[0]) / (2 * h) for e in np.eye(3)]
        np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-10)
        Hfd = np.array([(obj.value_and_gradient(k + h * e)[1] - obj.value_and_gradient(k - h * e)[1]) / (2 * h)
                        for e in np.eye(3)])
        np.testing.assert_allclose(obj.hessian(k), Hfd, rtol=1e-5, atol=1e-12)


@pytest.mark.parametrize("method", ["vertical", "horizontal"])
def test_solutions_satisfy_the_optimality_conditions(method):
    p = usrt.Parameters()
    sigma, wq = quadrature()
    a, b, cables = _coefficients(usrt.Tail(p), method, sigma)
    for constrained in (False, True):
        d = design(p, method, constrained)
        for seg in d.segments:
            idx = [j - 1 for j in seg.joints]
            obj = _Objective(a[:, idx], b[:, idx], wq, np.ones((len(cables), 2)))
            f, g = obj.value_and_gradient(d.k[idx])
            scale = 1e-9 * f
            if not constrained:
                assert np.abs(g).max() < scale
            else:
                k = d.k[idx]
                assert (k >= 0).all()
                free = k > 1e-9
                assert np.abs(g[free]).max(initial=0) < scale  # stationary in the free stiffnesses
                assert (g[~free] > -scale).all()                # and pushing against the bound elsewhere
            # a convex objective: no direction lowers it
            for e in np.vstack([np.eye(3), -np.eye(3)]):
                step = d.k[idx] + 1.0 * e
                if constrained:
                    step = np.maximum(step, 0.0)
                assert obj.value_and_gradient(step)[0] >= f - 1e-12 * f


@pytest.mark.parametrize("method", ["vertical", "horizontal"])
def test_unconstrained_is_never_worse(method):
    p = usrt.Parameters()
    free, bounded = design(p, method, False), design(p, method, True)
    assert (bounded.k >= 0).all()
    for a, b in zip(free.segments, bounded.segments):
        assert a.objective <= b.objective + 1e-12 * b.objective
    assert (free.k < 0).any()  # the bounds are active: the comparison has teeth


def test_segment_weights_change_only_that_segment():
    p = usrt.Parameters()
    base = design(p, "horizontal", True)
    w = np.ones((2, 2, 2))
    w[1] = [[3.0, 0.2], [0.5, 4.0]]
    other = design(p, "horizontal", True, weights=w)
    np.testing.assert_array_equal(other.k[:3], base.k[:3])
    assert np.abs(other.k[3:] - base.k[3:]).max() > 1.0


def test_unconstrained_vertical_optimum_ignores_the_weights():
    # docs/model.md section 6: every measure is least at the magnitude terms' own optimum
    p = usrt.Parameters()
    a = design(p, "vertical", False).k
    b = design(p, "vertical", False, weights=[[5.0, 0.1], [0.1, 5.0]]).k
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)


def test_quadrature_rules():
    x, w = quadrature(11, "simpson")
    assert np.sum(w * x**3) == pytest.approx(0.25, abs=1e-15)
    x, w = quadrature(5, "gauss")
    assert np.sum(w * x**9) == pytest.approx(0.1, abs=1e-15)
    a = design(usrt.Parameters(), "horizontal", True, points=101, rule="simpson").k
    b = design(usrt.Parameters(), "horizontal", True, points=20, rule="gauss").k
    np.testing.assert_allclose(a, b, atol=1e-3)
    with pytest.raises(ValueError, match="odd"):
        quadrature(100, "simpson")


def test_spring_checks_closed_form():
    p = usrt.Parameters()
    d = design(p, "zero")
    b = p.beta_lim
    for c in d.checks:
        lengths = []
        for phi in (b, -b):  # anchor distance with the upper anchor rotated by RY(phi)
            upper = np.array([[np.cos(phi), 0, np.sin(phi)], [0, 1, 0], [-np.sin(phi), 0, np.cos(phi)]]) @ \
                (np.array([0, 0, 0.075]) + np.asarray(p.p2))
            lower = np.array([0, 0, -0.005]) + np.asarray(p.p1)
            lengths.append(np.linalg.norm(lower - upper))
        assert c.length_min == pytest.approx(lengths[0], abs=1e-15)
        assert c.length_max == pytest.approx(lengths[1], abs=1e-15)
        assert c.fits_length and c.fits_extension is None
    tight = design(p, "zero", allowed_extension=0.01)
    assert all(c.fits_extension is False and not c.passes for c in tight.checks)
    short = design(usrt.Parameters(l_spg0=0.060), "zero")
    assert not any(c.fits_length for c in short.checks)


def test_unusable_springs_name_the_segment():
    p = usrt.Parameters(p2=[0.0, 0.0, -0.075])  # upper anchor on the joint centre: no lever
    with pytest.raises(SpringDesignError, match="segment 1: its springs do not change the tensions"):
        design(p, "horizontal")
    with pytest.raises(SpringDesignError, match="weights"):
        design(usrt.Parameters(), "vertical", weights=[-1.0, 1.0])
