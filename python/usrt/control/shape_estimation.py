"""The tail's shape, velocities and tensions from what the drives report, each cycle.

:class:`ShapeEstimator` takes one drive report a cycle (positions actual, torques
actual), turns it into paid-out lengths and tensions
(:class:`~usrt.control.cable_readings.CableReadings`), and estimates the state by one of
two models:

* ``"static"`` -- the engine's statics on the measured displacements: delta = u + e(T),
  each cable's paid-out length plus its elongation at the tension read, solved by
  ``Tail.static_trajectory`` one step at a time, warm-started from the last estimate and
  its taut set (a taut cable that would push hands over to the slack one, as along a
  static trajectory); the first report, and one after a failed solve, searches the pair
  sets. Velocities are backward differences of the shapes. No inertia: during fast motion
  the shape lags what the statics give. With cable friction (``mu_cable > 0``) the torque
  read is the motor's tension, the tie-off's through the routing holes' capstan gain: it is
  divided out at the last shape and the paid-out lengths' rates, and the statics see the
  friction at those rates.
* ``"kalman"`` -- the dynamic model in an extended Kalman filter
  (:class:`~usrt.control.kalman.ShapeKalmanFilter`), started at the first static estimate;
  a cable counts as taut (its constraint measured) where the predicted shape stretches
  it, or leaves it short by less than ``slack_gap``.

An unconverged static solve gives NaN and its status, never its last iterate.
:meth:`ShapeEstimator.run` estimates a recorded ``can_log.csv`` (:func:`read_drive_reports`).
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np

from usrt.control.cable_readings import CableElasticity, CableReadings
from usrt.control.kalman import SUBSTEPS, KalmanNoise, ShapeKalmanFilter
from usrt.csv_table import column_numbers, read_checked
from usrt.errors import InputError

MODELS = ("static", "kalman")


@dataclass
class ShapeEstimate:
    """One cycle's estimate: q, v (nq,) rad, rad/s; T (3, n_segments) N; taut, per segment
    the cables taken as taut; ``converged`` False with NaN values and the solver's
    ``status`` when the static solve failed."""

    t: float
    q: np.ndarray
    v: np.ndarray
    T: np.ndarray
    taut: Optional[tuple]
    converged: bool = True
    status: str = "converged"


@dataclass
class EstimatedRun:
    """Estimates of a sequence of reports: t (N,), q and v (N, nq), T (N, 3, n_segments),
    converged (N,)."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    T: np.ndarray
    converged: np.ndarray


class ShapeEstimator:
    """``tail``: the :class:`usrt.Tail` the drives move; ``module``: its
    :class:`~usrt.control.ActuationModule`; ``model``: ``"static"`` or ``"kalman"``;
    ``elasticity``: the cables' :class:`CableElasticity` (default rigid, the engine's
    model); ``motor``: the rotors' MotorModel (one, or one a motor); ``noise``:
    :class:`~usrt.control.kalman.KalmanNoise`; ``slack_gap``: m, how far the predicted
    shape may leave a cable short of its paid-out length for the filter still to take it
    as taut (a slack one is paid out by ``slack_margin``, 2 mm by default); ``keep``: keep
    every estimate in ``history`` (to measure it against a plant's state afterwards)."""

    def __init__(self, tail, module, model="static", elasticity=None, motor=None, noise=None, slack_gap=5e-4,
                 substeps=SUBSTEPS, keep=False):
        if model not in MODELS:
            raise InputError(f"ShapeEstimator model must be one of {', '.join(MODELS)}, got {model!r}")
        self.tail, self.module, self.model = tail, module, model
        self.elasticity = elasticity or CableElasticity()
        self.readings = CableReadings(module, tail.n_segments, motor)
        self.slack_gap = float(slack_gap)
        self.filter = ShapeKalmanFilter(tail, self.elasticity, noise or KalmanNoise(), substeps) \
            if model == "kalman" else None
        self.keep = keep
        self.reset()

    def reset(self):
        self.readings.reset()
        self.last = None       # the last converged static estimate: its warm start
        self.estimate = None   # the last estimate returned
        self.history = []      # with keep: every estimate since the reset
        self._t = None
        self._u = None         # the last paid-out lengths, for the cables' rates
        self._rate = None

    def update(self, t, counts, torque):
        """The estimate at controller time ``t`` (s) from positions actual (counts) and
        torques actual (N m), by motor in the module's order."""
        u, T_motor = self.readings.read(t, counts, torque)
        if self._u is None:
            rate = np.zeros_like(u)
        elif t > self._t:
            rate = (u - self._u) / (t - self._t)
        else:  # two reports at one time: the rate from the last interval
            rate = self._rate
        self._u, self._rate = u, rate
        if self.filter is None or self.filter.x is None:
            est = self._static(t, u, self._tie_off(T_motor, None if self.last is None else self.last.q, rate), rate)
            if self.filter is not None and est.converged:
                self.filter.reset(est.q, est.v, est.T)
        else:
            f = self.filter
            f.predict(t - self._t)
            T_read = self._tie_off(T_motor, f.q, rate)
            # the cables' own law: taut where the predicted shape stretches them (the encoders
            # are far better than the torque readings at telling a slack cable, 2 mm out, apart)
            taut = self.tail.cable_displacements(f.q) - u > -self.slack_gap
            f.correct(u, T_read, taut)
            est = ShapeEstimate(t, f.q, f.v, f.T, tuple(tuple(j + 1 for j in range(3) if taut[j, k])
                                                   for k in range(self.tail.n_segments)))
        self._t = t
        self.estimate = est
        if self.keep:
            self.history.append(est)
        return est

    def _tie_off(self, T_motor, q, rate):
        """The tie-off tensions of the motors' (3, n_segments): with cable friction
        (mu_cable > 0) the motor pulls T through the routing holes' capstan gain at the
        cables' rates (here the paid-out lengths'), which is linear in T, so T is the
        reading over the gain at the shape ``q`` (None: the straight tail, for a first
        report); without friction the reading itself."""
        if self.tail.params.mu_cable == 0.0:
            return T_motor
        q = np.zeros(self.tail.nq) if q is None or not np.isfinite(q).all() else q
        return T_motor / self.tail.cable_tensions(q, np.ones_like(T_motor), rate)["motor"]

    def _static(self, t, u, T_read, rate):
        delta = u + self.elasticity.elongation(T_read)
        last = self.last
        # with friction the cables' rates set the direction it acts in the statics
        rates = rate[None] if self.tail.params.mu_cable > 0.0 else None
        if last is None:
            r = self.tail.static_trajectory(delta[None], delta_rate_seq=rates)
        else:
            r = self.tail.static_trajectory(delta[None], q0=last.q, T0=last.T, taut=last.taut, delta_rate_seq=rates)
        if not r.converged[0]:
            self.last = None  # the next report searches again
            nan = np.full(self.tail.nq, np.nan)
            return ShapeEstimate(t, nan, nan.copy(), np.full((3, self.tail.n_segments), np.nan), None, False,
                                 r.status[0])
        q = r.q[0]
        if last is None:
            v = np.zeros_like(q)
        elif t > last.t:
            v = (q - last.q) / (t - last.t)
        else:  # the second report at one time
            v = last.v
        est = ShapeEstimate(t, q, v, r.T[0], r.taut[0])
        self.last = est
        return est

    def run(self, reports):
        """Estimates of a sequence of reports (:func:`read_drive_reports`, or (t, counts,
        torque) rows), from a fresh start: an :class:`EstimatedRun`."""
        self.reset()
        out = [self.update(t, c, tq) for t, c, tq in zip(*reports)]
        return EstimatedRun(np.array([e.t for e in out]), np.array([e.q for e in out]),
                            np.array([e.v for e in out]), np.array([e.T for e in out]),
                            np.array([e.converged for e in out]))


def read_drive_reports(path, module, phases=("approach", "stream", "settle")):
    """From a ``can_log.csv`` (:mod:`usrt.control.cycle_log`): the cycles of ``phases``
    whose every drive reported, as (t (N,), counts (N, motors), torque N m (N, motors)),
    the motors in ``module``'s order.

    :raises InputError: naming the file, the column and row, or a motor of the module the
        log does not hold."""
    path = str(path)
    _, _, _, cells = read_checked(path, ["t", "phase", "motor", "actual_counts", "torque_actual_Nm"])
    names = list(dict.fromkeys(cells["motor"]))
    m = len(names)
    order = []
    for motor in module.motors:
        if motor.name not in names:
            raise InputError(f"{path}: no rows of motor {motor.name!r} (the log holds {', '.join(names)})")
        order.append(names.index(motor.name))
    n = len(cells["motor"])
    if n % m or any(list(cells["motor"][i:i + m]) != names for i in range(0, n, m)):
        raise InputError(f"{path}: a cycle without one row for each motor ({', '.join(names)}), in order")
    t = column_numbers(path, "t", cells["t"])[::m]
    counts = column_numbers(path, "actual_counts", cells["actual_counts"]).reshape(-1, m)[:, order]
    torque = column_numbers(path, "torque_actual_Nm", cells["torque_actual_Nm"]).reshape(-1, m)[:, order]
    keep = np.isin(np.asarray(cells["phase"][::m]), phases) & np.isfinite(counts).all(axis=1) & \
        np.isfinite(torque).all(axis=1)
    return t[keep], counts[keep], torque[keep]
