"""The tail's motion and momentum written out for the tests from its kinematics alone
(positions and rotations of ``Tail.kinematics``, differentiated by central differences
along the joint velocities), independent of the engine's recursions: COM velocities,
angular velocities, linear and angular momentum, on a fixed base, on a moving one, and
with the floating body that carries it."""

import numpy as np

import usrt


def unskew(W):
    return np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2.0


def link_motion(tail, q, v, h=1e-6):
    """(coms (n, 3), com velocities (n, 3), rotations (n, 3, 3), angular velocities (n, 3)),
    base axes, relative to the base: c' and w from R' R^T, by central differences."""
    plus, minus, here = tail.kinematics(q + h * v), tail.kinematics(q - h * v), tail.kinematics(q)
    c_dot = (plus["coms"] - minus["coms"]) / (2 * h)
    R = here["rotations"][1:]
    R_dot = (plus["rotations"][1:] - minus["rotations"][1:]) / (2 * h)
    w = np.array([unskew(Rd @ Ri.T) for Rd, Ri in zip(R_dot, R)])
    return here["coms"], c_dot, R, w


def inertias(tail, R):
    """R_j diag(I_j) R_j^T for each link, kg m^2."""
    return np.array([Rj @ np.diag(Ij) @ Rj.T for Rj, Ij in zip(R, tail.params.inertia)])


def tail_momentum(tail, q, v):
    """Linear momentum P and angular momentum about o_1, H_o, of the links on a fixed base."""
    m = tail.params.mass
    c, c_dot, R, w = link_motion(tail, q, v)
    I = inertias(tail, R)
    P = (m[:, None] * c_dot).sum(axis=0)
    H = sum(np.cross(cj, mj * vj) + Ij @ wj for cj, vj, mj, Ij, wj in zip(c, c_dot, m, I, w))
    return P, H


def world_motion(tail, q, v, R_b, p_b, u_b, omega_b):
    """The links in the world, the base at p_b (velocity u_b, world) turned by R_b with the
    angular velocity omega_b (base axes): (positions, velocities, angular velocities,
    inertias) of the links, world axes."""
    c, c_dot, R, w = link_motion(tail, q, v)
    x = p_b + c @ R_b.T
    x_dot = u_b + (np.cross(omega_b, c) + c_dot) @ R_b.T
    omega = (omega_b + w) @ R_b.T
    I = np.array([R_b @ Ij @ R_b.T for Ij in inertias(tail, R)])
    return x, x_dot, omega, I


def system(tail, body, q, v, orientation, velocity, omega):
    """World-frame totals of tail and body, o_1 taken at the origin (the momenta do not
    depend on where it is): mass, centre of mass, linear momentum and angular momentum
    about the centre of mass."""
    R = usrt.BasePose(orientation=orientation).rotation
    c, c_dot, Rl, w = link_motion(tail, q, v)
    I = inertias(tail, Rl)
    masses = np.r_[body.mass, tail.params.mass]
    x = np.vstack([body.com, c]) @ R.T
    x_dot = velocity + np.vstack([np.cross(omega, body.com), np.cross(omega, c) + c_dot]) @ R.T
    spin = np.vstack([body.inertia @ omega, [Ij @ (omega + wj) for Ij, wj in zip(I, w)]]) @ R.T
    M = masses.sum()
    com = masses @ x / M
    P = masses @ x_dot
    H = sum(np.cross(xj - com, mj * (vj - P / M)) for xj, vj, mj in zip(x, x_dot, masses)) + spin.sum(axis=0)
    return M, com, P, H
