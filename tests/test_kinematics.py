"""Kinematics against closed forms; J and J-dot q-dot against finite differences."""

import numpy as np
import pytest

from helpers import central_difference

R_HL, L_J2D, L_J2J, L_D2J0 = 0.0325, 0.075, 0.080, 0.005


def test_straight_tail(tail):
    k = tail.kinematics(np.zeros(12))
    np.testing.assert_allclose(k["joints"], [[0, 0, L_J2J * i] for i in range(6)], atol=1e-16)
    np.testing.assert_allclose(k["disks"][0], [0, 0, -L_D2J0], atol=1e-16)
    np.testing.assert_allclose(k["disks"][1:], [[0, 0, L_J2J * i + L_J2D] for i in range(6)], atol=1e-16)
    np.testing.assert_allclose(k["coms"], [[0, 0, L_J2J * i + 0.072] for i in range(6)], atol=1e-16)
    holes = k["holes"]
    # cable 1 at the bottom (-x), cable 2 on -y, cable 3 on +y, r_hl from each disk centre
    np.testing.assert_allclose(holes[:, 0, :2], [[-R_HL, 0]] * 7, atol=1e-16)
    assert (holes[:, 1, 1] < 0).all() and (holes[:, 2, 1] > 0).all()
    # hole-to-hole distance L_H2H0 in every subsegment: delta(0) = 0
    np.testing.assert_allclose(np.linalg.norm(np.diff(holes, axis=0), axis=2), 0.080, atol=1e-16)
    np.testing.assert_allclose(tail.cable_displacements(np.zeros(12)), 0.0, atol=1e-16)
    np.testing.assert_allclose(k["pitch_axes"], [[0, 1, 0]] * 6)
    np.testing.assert_allclose(k["yaw_axes"], [[1, 0, 0]] * 6)


@pytest.mark.parametrize("joint", [1, 4])
@pytest.mark.parametrize("angle", [-0.4, 0.25])
def test_single_pitch_bend_closed_form(tail, joint, angle):
    q = np.zeros(12)
    q[joint - 1] = angle
    k = tail.kinematics(q)
    # links beyond the joint rotate rigidly about it, in the x-z plane
    o = k["joints"][joint - 1]
    c, s = np.cos(angle), np.sin(angle)
    for i in range(joint, 7):
        along = L_J2J * (i - joint) + L_J2D
        np.testing.assert_allclose(k["disks"][i], o + along * np.array([s, 0, c]), atol=1e-15)
    # chord of cable 1 in the bent subsegment, from the planar geometry
    below = L_D2J0 if joint == 1 else L_J2J - L_J2D
    x1, z1 = -R_HL * c + L_J2D * s, R_HL * s + L_J2D * c
    ell = np.hypot(x1 + R_HL, z1 + below)
    d = tail.cable_displacements(q)
    assert d[0, 1] == pytest.approx(ell - 0.080, abs=1e-15)
    assert d[0, 0] == pytest.approx(ell - 0.080 if joint <= 3 else 0.0, abs=1e-15)
    assert np.sign(d[0, 1]) == np.sign(angle)  # bending up lengthens the bottom cable
    assert d[1, 1] == pytest.approx(d[2, 1], abs=1e-15)


def test_single_yaw_bend_shortens_cable_two(tail):
    q = np.zeros(12)
    q[6 + 1] = 0.3  # theta_2 bends towards -y
    k = tail.kinematics(q)
    np.testing.assert_allclose(k["disks"][2], [0, -L_J2D * np.sin(0.3), L_J2J + L_J2D * np.cos(0.3)], atol=1e-15)
    d = tail.cable_displacements(q)
    assert d[1, 0] < 0 < d[2, 0]


def test_jacobian_matches_finite_differences(tail, rng):
    for _ in range(20):
        q = rng.uniform(-0.5, 0.5, 12)
        J = tail.cable_jacobian(q)
        Jfd = central_difference(lambda x: tail.cable_displacements(x).T.ravel(), q)
        np.testing.assert_allclose(J, Jfd, atol=1e-9)
        assert not J[:3, [3, 4, 5, 9, 10, 11]].any()  # segment 1 cables skip joints 4..6


def test_jdot_qdot_matches_finite_differences(tail, rng):
    for _ in range(10):
        q, qd = rng.uniform(-0.5, 0.5, 12), rng.uniform(-3, 3, 12)
        h = 1e-6
        fd = (tail.cable_jacobian(q + h * qd) @ qd - tail.cable_jacobian(q - h * qd) @ qd) / (2 * h)
        np.testing.assert_allclose(tail.cable_jacobian_dot_qdot(q, qd), fd, atol=1e-7)


def test_rotations_are_orthonormal_and_follow_the_convention(tail, rng):
    q = rng.uniform(-0.5, 0.5, 12)
    R = tail.kinematics(q)["rotations"]
    for Ri in R:
        np.testing.assert_allclose(Ri @ Ri.T, np.eye(3), atol=1e-14)
    def ry(a):
        return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    def rx(a):
        return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    expected = np.eye(3)
    for i in range(6):
        expected = expected @ ry(q[i]) @ rx(q[6 + i])
        np.testing.assert_allclose(R[i + 1], expected, atol=1e-14)
