"""The tail linearised about a static equilibrium: its modes (eigenvalues, natural
frequencies, damping ratios) with the taut cables held, and the frequency response from
the taut cables' displacements to the body wrench.

About an equilibrium (q0, T0) at rest the joint equations r(q, v, v', T) = 0 of the
dynamic model (``Tail.joint_equations``) linearise to

    M dq'' + C dq' + K dq = -(dr/dT) dT,        J_S dq = d delta_S,

with M = -dr/dv' (the mass matrix), C = -dr/dv (damping: the inertia's velocity terms
are quadratic and vanish at rest), K = -dr/dq (``Tail.static_stiffness``: at rest only the
static rows depend on q; it holds the cables' geometric stiffness at the tensions T0) and
J_S the taut cables' rows of the cable Jacobian. The dynamic model's stabilised constraint
(Kp, Kv) holds J_S dq = d delta_S exactly in steady state, so the response is that of the
DAE, not of its stabilisation. The slack followers stay slack for small motions and do
not enter. The body wrench linearises the same way, from ``Tail.body_wrench``.

The model is frictionless: the capstan friction of the routing holes (``mu_cable > 0``,
docs/model.md section 10) has no linearisation at rest -- it turns over with the sign of
each cable's rate, and its tanh regularisation would read as a viscous damping of
mu T Psi / v_eps per cable, an artefact of v_eps --, so :func:`linearize` refuses a tail with
friction rather than answer for the frictionless one.

Derivatives of functions that are linear or quadratic in an argument (v', T; v at rest)
are central differences, exact up to rounding; the q-derivatives come from the engine's
analytic stiffness and a central difference of the body wrench.
"""

from dataclasses import dataclass
from typing import Tuple

import numpy as np

from usrt.errors import InputError, SolverError

_STEP = 1e-6  # central-difference step in q (rad); h^2 truncation and rounding both near 1e-12


def _central(f, x0, step):
    """Columns d f / d x_i at x0 by central differences, (len(f(x0)), len(x0))."""
    cols = []
    for i in range(len(x0)):
        e = np.zeros_like(x0)
        e[i] = step
        cols.append((np.asarray(f(x0 + e)) - np.asarray(f(x0 - e))) / (2 * step))
    return np.stack(cols, axis=1)


def bend_direction(direction, n_links):
    """The uniform bend of unit amplitude in ``direction`` (rad, from up -- positive phi,
    towards +x -- to positive theta, towards -y): q = (cos d, ..., sin d, ...), (2 n_links,)."""
    return np.concatenate([np.full(n_links, np.cos(direction)), np.full(n_links, np.sin(direction))])


@dataclass
class Modes:
    """The tail's modes with its taut cables held: eigenvalues (rad/s, complex; one per
    underdamped pair, Im > 0, and each overdamped real root), sorted by natural frequency."""

    eigenvalues: np.ndarray
    natural_frequency_hz: np.ndarray   # |lambda| / 2 pi
    damping_ratio: np.ndarray          # -Re(lambda) / |lambda|


@dataclass
class Linearization:
    """The linear model about (q0, T0) with the taut cables ``cables``; see the module."""

    q0: np.ndarray                     # (nq,) rad
    T0: np.ndarray                     # (3, n_segments) N
    taut: Tuple[Tuple[int, ...], ...]  # per segment, the taut cables' numbers
    cables: Tuple[Tuple[int, int], ...]  # the inputs: (segment, cable), 1-based, in J_S's row order
    M: np.ndarray                      # (nq, nq) kg m^2
    C: np.ndarray                      # (nq, nq) N m s/rad
    K: np.ndarray                      # (nq, nq) N m/rad
    J: np.ndarray                      # (n_inputs, nq) m/rad: J_S
    B: np.ndarray                      # (nq, n_inputs): dr/dT, N m/N
    W_q: np.ndarray                    # (6, nq): d(body wrench)/dq
    W_v: np.ndarray                    # (6, nq): d/dv (zero at rest; kept for the form)
    W_a: np.ndarray                    # (6, nq): d/dv'

    def modes(self):
        """Eigenvalues of M z'' + C z' + K z = 0 on the motions the held cables allow
        (the null space of J_S)."""
        N = _null_space(self.J) if len(self.J) else np.eye(len(self.q0))
        Mn, Cn, Kn = (N.T @ A @ N for A in (self.M, self.C, self.K))
        n = Mn.shape[0]
        Minv = np.linalg.inv(Mn)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ Kn, -Minv @ Cn]])
        lam = np.linalg.eigvals(A)
        scale = np.abs(lam).max() if lam.size else 1.0
        keep = lam[(lam.imag > 1e-9 * scale) | (np.abs(lam.imag) <= 1e-9 * scale)]
        keep = np.where(np.abs(keep.imag) <= 1e-9 * scale, keep.real + 0j, keep)
        keep = keep[np.argsort(np.abs(keep))]
        wn = np.abs(keep)
        with np.errstate(invalid="ignore", divide="ignore"):
            zeta = np.where(wn > 0, -keep.real / wn, np.nan)
        return Modes(eigenvalues=keep, natural_frequency_hz=wn / (2 * np.pi), damping_ratio=zeta)

    def response(self, frequencies_hz, inputs=None):
        """The body wrench's complex amplitude per unit input amplitude at each frequency:
        (n_freq, 6, n_inputs) N/m and N m/m, or (n_freq, 6) for ``inputs`` (n_inputs,) --
        one pattern of the taut cables' displacements, m (e.g. :meth:`bend_inputs`)."""
        f = np.atleast_1d(np.asarray(frequencies_hz, float))
        nq, m = len(self.q0), len(self.cables)
        D = np.eye(m) if inputs is None else np.asarray(inputs, float).reshape(m, 1)
        out = []
        for w in 2 * np.pi * f:
            A = np.block([[self.K + 1j * w * self.C - w * w * self.M, self.B], [self.J, np.zeros((m, m))]])
            X = np.linalg.solve(A, np.vstack([np.zeros((nq, D.shape[1])), D]))[:nq]
            out.append((self.W_q + 1j * w * self.W_v - w * w * self.W_a) @ X)
        H = np.array(out)
        return H[:, :, 0] if inputs is not None else H

    def taut_inputs(self, delta):
        """The taut cables' entries of a cable displacement ``delta`` (3, n_segments), m, in
        the inputs' order (:attr:`cables`)."""
        delta = np.asarray(delta, float)
        return np.array([delta[j - 1, k - 1] for k, j in self.cables])

    def bend_inputs(self, tail, direction):
        """The taut cables' displacements (m) per radian of a uniform bend in ``direction``
        about q0 (:func:`bend_direction`)."""
        full = tail.cable_jacobian(self.q0) @ bend_direction(direction, tail.n_links)
        return self.taut_inputs(full.reshape(tail.n_segments, 3).T)


def _null_space(J):
    _, s, Vt = np.linalg.svd(J)
    rank = int((s > 1e-12 * s.max()).sum())
    return Vt[rank:].T


def linearize(tail, delta=None, taut=None, base=None):
    """The linear model about the static equilibrium at cable displacements ``delta``
    (3, n_segments), m (default zero: the straight command). ``taut`` fixes the taut
    cables (per segment a tuple of cable numbers, as ``Tail.solve_static`` takes it;
    ``((), ())`` for the tail hanging on its springs, at ``Tail.solve_unloaded``'s shape).

    :raises SolverError: when the equilibrium does not converge or a taut cable pushes.
    :raises InputError: for a tail with cable friction (``mu_cable > 0``).
    """
    if tail.params.mu_cable > 0:
        raise InputError(f"linearize: mu_cable = {tail.params.mu_cable:g}: the small-signal model is frictionless "
                         f"(the holes' friction has no linearisation at rest); linearise the tail with mu_cable = 0, "
                         f"or run the dynamic model (Tail.simulate), which has it")
    S = tail.n_segments
    unloaded = taut is not None and all(len(c) == 0 for c in taut)
    if unloaded:
        r = tail.solve_unloaded(base=base)
    else:
        r = tail.solve_static(np.zeros((3, S)) if delta is None else delta, taut=taut, base=base)
    if not r.converged or not r.physical:
        raise SolverError(f"no static equilibrium to linearise about: {r.status} ({r.message})", status=r.status,
                          residual=r.residual)
    q0 = np.asarray(r.q)
    T0 = np.zeros((3, S)) if unloaded else np.asarray(r.T)
    taut = ((),) * S if unloaded else tuple(tuple(c) for c in r.taut)
    cables = tuple((k + 1, j) for k in range(S) for j in taut[k])
    nq = tail.nq
    zero = np.zeros(nq)
    rows = [3 * (k - 1) + (j - 1) for k, j in cables]
    J = tail.cable_jacobian(q0)[rows]
    K = -np.asarray(tail.static_stiffness(q0, T0))
    M = np.asarray(tail.mass_matrix(q0))
    C = -_central(lambda v: tail.joint_equations(q0, v, zero, T0, base=base), zero, 1.0)

    def tensions(x):
        T = T0.copy()
        for (k, j), value in zip(cables, x):
            T[j - 1, k - 1] = value
        return tail.joint_equations(q0, zero, zero, T, base=base)

    base_T = np.array([T0[j - 1, k - 1] for k, j in cables])
    B = -_central(tensions, base_T, 1.0) if cables else np.zeros((nq, 0))
    W_q = _central(lambda q: tail.body_wrench(q, zero, zero, base=base), q0, _STEP)
    W_v = _central(lambda v: tail.body_wrench(q0, v, zero, base=base), zero, 1.0)
    W_a = _central(lambda a: tail.body_wrench(q0, zero, a, base=base), zero, 1.0)
    return Linearization(q0=q0, T0=T0, taut=taut, cables=cables, M=M, C=C, K=K, J=J, B=B, W_q=W_q, W_v=W_v, W_a=W_a)
