"""The small-signal model (usrt.linearize): its modes against the eigenvalues of M^-1 K
computed here from the energy alone (finite differences of the potential, the mass matrix,
the null space of the held cables), its damping against the damping rows, and its
frequency response against the dynamic model driven at a small amplitude."""

import numpy as np
import pytest

import usrt
from usrt.capability import sinusoid
from usrt.capability.small_signal import bend_direction
from usrt.control import ActuationModule

from helpers import central_difference


def energy_hessian(f, x, h=1e-4):
    """Second derivatives of the scalar f at x by central differences (error ~h^2)."""
    n = len(x)
    H = np.empty((n, n))
    for a in range(n):
        for b in range(a, n):
            ea, eb = np.zeros(n), np.zeros(n)
            ea[a], eb[b] = h, h
            H[a, b] = H[b, a] = (f(x + ea + eb) - f(x + ea - eb) - f(x - ea + eb) + f(x - ea - eb)) / (4 * h * h)
    return H


def undamped_frequencies(M, K):
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    assert (w2 > 0).all()
    return np.sqrt(w2) / (2 * np.pi)


def test_passive_modes_at_the_straight_pose_are_those_of_M_inverse_K():
    p = usrt.Parameters()
    p.k_ex = usrt.springs.zero_actuation(p)   # the straight pose is the unloaded equilibrium
    p.c_dmp = np.zeros(6)
    tail = usrt.Tail(p)
    lin = usrt.linearize(tail, taut=((), ()))
    assert np.abs(lin.q0).max() < 1e-6
    K = energy_hessian(tail.potential_energy, lin.q0)
    f = undamped_frequencies(tail.mass_matrix(lin.q0), K)
    modes = lin.modes()
    assert len(modes.natural_frequency_hz) == tail.nq
    np.testing.assert_allclose(modes.natural_frequency_hz, f, rtol=1e-5)
    np.testing.assert_allclose(modes.damping_ratio, 0.0, atol=1e-9)


def test_held_cable_modes_include_the_tensions_geometric_stiffness():
    tail = usrt.Tail()                        # the spec's springs: the straight command pulls two cables a segment
    lin = usrt.linearize(tail)
    assert all(len(c) == 2 for c in lin.taut) and (lin.T0 > 0.05).sum() == 4
    T0 = lin.T0.T.ravel()                     # delta.T.ravel() order, as the Jacobian's rows
    # the Lagrangian's Hessian: the potential plus the taut cables' tension times their displacement
    K = energy_hessian(lambda q: tail.potential_energy(q) + T0 @ tail.cable_displacements(q).T.ravel(), lin.q0)
    J = tail.cable_jacobian(lin.q0)[[3 * (k - 1) + j - 1 for k, j in lin.cables]]
    N = np.linalg.svd(J)[2][len(J):].T        # the motions the held cables allow
    M = tail.mass_matrix(lin.q0)
    f = undamped_frequencies(N.T @ M @ N, N.T @ K @ N)
    damped = lin.modes()
    # the damped model's undamped frequencies: sqrt of the same eigenproblem from its own K
    Mn, Kn = N.T @ lin.M @ N, N.T @ lin.K @ N
    np.testing.assert_allclose(undamped_frequencies(Mn, Kn), f, rtol=1e-5)
    assert len(damped.eigenvalues) >= tail.nq - len(J)
    assert (damped.eigenvalues.real < 0).all()   # damped and stable
    # C is the damping rows' derivative: c_dmp per joint on the straight pose
    Cd = -central_difference(lambda v: tail.damping_forces(lin.q0, v), np.zeros(tail.nq))
    np.testing.assert_allclose(lin.C, Cd, atol=1e-9)


@pytest.mark.parametrize("direction_deg", [0.0, 90.0])
def test_response_matches_the_dynamic_model_at_a_small_amplitude(direction_deg):
    tail = usrt.Tail()
    module = ActuationModule().validate()
    f, a, d = 2.0, np.radians(0.3), np.radians(direction_deg)
    lin = usrt.linearize(tail)
    # a sin(w t) is Re(-i a e^{i w t}): the input's complex amplitude is -i a
    # the envelope's motion is a sin(w t) u on every cable: the taut ones' is the model's input
    predicted = lin.response(f, lin.taut_inputs(sinusoid.pattern(tail, d)))[0] * (-1j * a)
    run = sinusoid.simulate(tail, module, f, d, a, sinusoid.Cycles(ramp=1, settle=2, measure=2, samples=64),
                            usrt.SimulationOptions(rtol=1e-8, atol=1e-10))
    simulated = sinusoid.first_harmonic(run.t, run.body_wrench, f)
    moment, force = slice(3, 6), slice(0, 3)
    scale = np.abs(predicted[moment]).max()
    assert scale > 1e-3                                               # a moment worth comparing, N m
    np.testing.assert_allclose(simulated[moment], predicted[moment], rtol=0, atol=0.005 * scale)
    np.testing.assert_allclose(simulated[force], predicted[force], rtol=0, atol=0.005 * np.abs(predicted[force]).max())


def test_bend_inputs_are_the_taut_cables_rates_along_the_bend_at_q0():
    tail = usrt.Tail()
    lin = usrt.linearize(tail)
    d = np.radians(40.0)
    n = bend_direction(d, 6)
    full = central_difference(lambda s: tail.cable_displacements(lin.q0 + s[0] * n).T.ravel(), np.zeros(1))[:, 0]
    rows = [3 * (k - 1) + j - 1 for k, j in lin.cables]
    np.testing.assert_allclose(lin.bend_inputs(tail, d), full[rows], rtol=1e-7, atol=1e-12)


def test_bend_direction_is_a_unit_bend_per_joint():
    n = bend_direction(np.radians(30.0), 6)
    np.testing.assert_allclose(n[:6] ** 2 + n[6:] ** 2, 1.0)
    np.testing.assert_allclose(n[:6], np.cos(np.radians(30.0)))
