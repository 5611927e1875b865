"""Mass matrix and bias: cross-checked against the joint equations, against an
independent Jacobian assembly from the kinematics, and against Lagrange's equations."""

import numpy as np

from helpers import central_difference


def test_mass_matrix_is_symmetric_positive_definite(tail, rng):
    for _ in range(20):
        M = tail.mass_matrix(rng.uniform(-1, 1, 12))
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0


def test_joint_equations_are_linear_in_qdd_with_matrix_minus_m(tail, rng):
    for _ in range(10):
        q, qd = rng.uniform(-1, 1, 12), rng.uniform(-3, 3, 12)
        T = rng.uniform(0, 5, (3, 2))
        r0 = tail.joint_equations(q, qd, np.zeros(12), T)
        cols = np.stack([tail.joint_equations(q, qd, e, T) - r0 for e in np.eye(12)], axis=1)
        np.testing.assert_allclose(cols, -tail.mass_matrix(q), atol=1e-15)
        qdd = rng.uniform(-10, 10, 12)
        np.testing.assert_allclose(tail.joint_equations(q, qd, qdd, T), r0 + cols @ qdd, atol=1e-13)


def test_mass_matrix_equals_jacobian_assembly(tail, rng):
    """M = sum m Jc^T Jc + Jw^T I Jw with Jc and Jw from finite differences of the kinematics."""
    p = tail.params
    for _ in range(5):
        q = rng.uniform(-1, 1, 12)
        k = tail.kinematics(q)
        Jc = central_difference(lambda x: tail.kinematics(x)["coms"], q)  # (6, 3, 12)
        dR = central_difference(lambda x: tail.kinematics(x)["rotations"], q)  # (7, 3, 3, 12)
        M = np.zeros((12, 12))
        for i in range(6):
            R = k["rotations"][i + 1]
            W = np.einsum("abq,cb->acq", dR[i + 1], R)  # dR/dq R^T = [w]x per coordinate
            Jw = np.stack([W[2, 1], W[0, 2], W[1, 0]])
            I = R @ np.diag(p.inertia[i]) @ R.T
            M += p.mass[i] * Jc[i].T @ Jc[i] + Jw.T @ I @ Jw
        np.testing.assert_allclose(tail.mass_matrix(q), M, atol=1e-9 * abs(M).max())


def test_bias_matches_lagrange(tail, rng):
    """h = Mdot qd - dK/dq, K = qd^T M(q) qd / 2."""
    eps = 1e-6
    for _ in range(10):
        q, qd = rng.uniform(-1, 1, 12), rng.uniform(-3, 3, 12)
        Mdot = (tail.mass_matrix(q + eps * qd) - tail.mass_matrix(q - eps * qd)) / (2 * eps)
        dK = central_difference(lambda x: np.array([0.5 * qd @ tail.mass_matrix(x) @ qd]), q)[0]
        np.testing.assert_allclose(tail.bias_forces(q, qd), Mdot @ qd - dK, atol=1e-8)


def test_energy_is_kinetic_plus_potential(tail, rng):
    q, qd = rng.uniform(-0.6, 0.6, 12), rng.uniform(-3, 3, 12)
    kinetic = 0.5 * qd @ tail.mass_matrix(q) @ qd
    assert abs(tail.kinetic_energy(q, qd) - kinetic) < 1e-14
    assert abs(tail.energy(q, qd) - kinetic - tail.potential_energy(q)) < 1e-14
