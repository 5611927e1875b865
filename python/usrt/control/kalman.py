"""The extended Kalman filter over the tail's dynamic state, for the shape estimator.

State x = (q, v, T): the joint angles and rates of the dynamic model and the cable
tensions, its algebraic variables, carried as a random walk and fixed by the
measurements. Prediction: the joint equations, M(q) q'' = r(q, q', T) (the engine's
``joint_equations`` at q'' = 0 and ``mass_matrix``), by semi-implicit Euler in substeps
of the cycle (the covariance by the same steps' second-order transition). Measurements: each taut cable's paid-out length, u = delta(q) - e(T) (its
constraint, with the cables' elongation, :class:`~usrt.control.cable_readings.CableElasticity`),
a taut cable's tension as its motor reports it, and a slack one's as zero.

Linearisation: d q''/d T = -M^-1 J^T and the measurement rows d delta/d q = J are the
engine's analytic cable Jacobian (``cable_jacobian``); the bindings have no Jacobian of
the joint equations in q and q' (``static_stiffness`` is the static part only, at fixed
T, without damping and inertia), so d q''/d q and d q''/d q' are forward differences of
q'' -- the one place the filter differentiates numerically.
"""

from dataclasses import dataclass

import numpy as np

from usrt.errors import InputError

FD_STEP = 1e-7  # rad, rad/s: the forward-difference step of q'' in q and q'
# Euler steps a 4 ms cycle: the default tail's fastest mode (the light last links on their joint
# damping, |lambda| ~ 2900/s) wants h |lambda| < 2; 12 keep it near 1
SUBSTEPS = 12


@dataclass
class KalmanNoise:
    """Standard deviations of the filter's noise (SI).

    ``acceleration``: process noise on q'', rad/s^2 (what the model leaves out: the
    cables' damping, unmodelled loads); ``tension_rate``: the tensions' random walk,
    N/sqrt(s); ``paid_out``: a paid-out length's measurement, m (default: the encoder's
    quantisation, a count / sqrt(12), at the default spool and gear); ``tension``: a
    tension reading, N; ``slack_tension``: a slack cable's zero tension, N.
    """

    acceleration: float = 30.0
    tension_rate: float = 3000.0
    paid_out: float = 4.4e-7
    tension: float = 200.0
    slack_tension: float = 0.5

    def __post_init__(self):
        for name in ("acceleration", "tension_rate", "paid_out", "tension", "slack_tension"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise InputError(f"Kalman noise {name} must be a finite number > 0, got {v!r}")


class ShapeKalmanFilter:
    """``tail``: a :class:`usrt.Tail`; ``elasticity``: the cables' law; ``noise``:
    :class:`KalmanNoise`; ``substeps``: Euler steps a prediction."""

    def __init__(self, tail, elasticity, noise=None, substeps=SUBSTEPS):
        self.tail, self.elasticity = tail, elasticity
        self.noise = noise or KalmanNoise()
        self.substeps = int(substeps)
        if self.substeps < 1:
            raise InputError(f"Kalman substeps must be >= 1, got {substeps!r}")
        self.n, self.S = tail.nq, tail.n_segments
        self.m = 3 * self.S
        self.x = self.P = None

    # T is carried in Jacobian-row order: cable 1..3 of segment 1, then segment 2 (delta.T.ravel())
    def _cables(self, flat):
        return np.asarray(flat).reshape(self.S, 3).T

    @staticmethod
    def _flat(cables):
        return np.asarray(cables).T.ravel()

    def reset(self, q, v, T, spread=(1e-3, 1e-1, 5.0)):
        """Start from (q, v, T (3, n_segments)) with standard deviations ``spread`` (rad,
        rad/s, N)."""
        n, m = self.n, self.m
        self.x = np.concatenate([q, v, self._flat(np.maximum(T, 0.0))])
        self.P = np.diag(np.concatenate([np.full(n, spread[0] ** 2), np.full(n, spread[1] ** 2),
                                         np.full(m, spread[2] ** 2)]))

    @property
    def q(self):
        return self.x[:self.n].copy()

    @property
    def v(self):
        return self.x[self.n:2 * self.n].copy()

    @property
    def T(self):
        return self._cables(self.x[2 * self.n:])

    def acceleration(self, q, v, T_flat):
        """q'' of the joint equations, M q'' = r(q, q', q''=0, T)."""
        r = self.tail.joint_equations(q, v, np.zeros(self.n), self._cables(T_flat))
        return np.linalg.solve(self.tail.mass_matrix(q), r)

    def predict(self, dt):
        n, m = self.n, self.m
        q, v, T = self.x[:n], self.x[n:2 * n], self.x[2 * n:]
        a0 = self.acceleration(q, v, T)
        # the continuous Jacobian of (q', v', T') at the prior
        A = np.zeros((2 * n + m, 2 * n + m))
        A[:n, n:2 * n] = np.eye(n)
        for i in range(n):
            e = np.zeros(n)
            e[i] = FD_STEP
            A[n:2 * n, i] = (self.acceleration(q + e, v, T) - a0) / FD_STEP
            A[n:2 * n, n + i] = (self.acceleration(q, v + e, T) - a0) / FD_STEP
        J = self.tail.cable_jacobian(q)
        A[n:2 * n, 2 * n:] = -np.linalg.solve(self.tail.mass_matrix(q), J.T)
        h = dt / self.substeps
        for _ in range(self.substeps):
            v = v + h * self.acceleration(q, v, T)
            q = q + h * v
        Ah = A * h
        Phi = np.linalg.matrix_power(np.eye(2 * n + m) + Ah + 0.5 * Ah @ Ah, self.substeps)
        s = self.noise
        Q = np.zeros_like(Phi)
        qa = s.acceleration ** 2
        Q[:n, :n] = np.eye(n) * qa * dt ** 4 / 4
        Q[:n, n:2 * n] = Q[n:2 * n, :n] = np.eye(n) * qa * dt ** 3 / 2
        Q[n:2 * n, n:2 * n] = np.eye(n) * qa * dt ** 2
        Q[2 * n:, 2 * n:] = np.eye(m) * s.tension_rate ** 2 * dt
        self.x = np.concatenate([q, v, T])
        self.P = Phi @ self.P @ Phi.T + Q

    def correct(self, u, T_read, taut):
        """u and T_read (3, n_segments): paid-out lengths and tension readings; ``taut``
        (3, n_segments) bool: the cables whose constraint holds (their u measured)."""
        n, m = self.n, self.m
        q, T = self.x[:n], self.x[2 * n:]
        rows = np.flatnonzero(self._flat(taut))
        e = self.elasticity
        u_pred = self._flat(self.tail.cable_displacements(q))[rows] - e.elongation(T[rows])
        H = np.zeros((len(rows) + m, 2 * n + m))
        H[:len(rows), :n] = self.tail.cable_jacobian(q)[rows]
        H[np.arange(len(rows)), 2 * n + rows] = -e.compliance(T[rows])
        H[len(rows):, 2 * n:] = np.eye(m)
        # a slack cable carries nothing: its tension is measured as zero, whatever its motor reads
        slack = ~self._flat(taut)
        z = np.concatenate([self._flat(u)[rows], np.where(slack, 0.0, self._flat(T_read))])
        zp = np.concatenate([u_pred, T])
        s = self.noise
        R = np.diag(np.concatenate([np.full(len(rows), s.paid_out ** 2),
                                    np.where(slack, s.slack_tension, s.tension) ** 2]))
        P = self.P
        Sm = H @ P @ H.T + R
        K = np.linalg.solve(Sm, H @ P).T
        self.x = self.x + K @ (z - zp)
        IKH = np.eye(len(self.x)) - K @ H
        self.P = IKH @ P @ IKH.T + K @ R @ K.T  # Joseph form: P stays symmetric and positive
        self.x[2 * n:] = np.maximum(self.x[2 * n:], 0.0)  # a cable cannot push
