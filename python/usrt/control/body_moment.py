"""Body-moment tracking: a moment the tail is to exert on the body that carries it (a
yaw-turn or a roll-rejection moment for a legged robot), turned into a tail motion by the
model, and the moment a run through the plant achieved against it.

:func:`plan_body_moment` finds the joint motion whose body moment (docs/model.md section 8:
``M_b`` about o_1 in base axes, weight and inertia; :meth:`usrt.Tail.body_wrench`) is the
target's, in the least-squares sense: each segment bends uniformly (its links share phi and
theta, the shapes its cables make), each angle a cubic B-spline in time (``knot_s`` apart),
within the joint stops (every coefficient within beta_lim / sqrt 2: the spline within it
too), with small weights on the angles and their accelerations for the motion the moment
leaves free (four angles a sample for three moments). The moment's residual is the plan's
figure: a target the tail cannot make (too large, too fast, against a stop) is reported
with its RMS error, never planned silently. :func:`body_moment_setpoints` turns the plan
into the module's setpoints through the static model and runs the tail on elastic cables
under them; the motors' limits are the setpoints' check (a plan beyond them is refused).
:func:`tracking_error` is the figure of a run: the moment achieved against the target.
"""

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline

from usrt.control.cable_readings import CableElasticity, CableReadings
from usrt.control.dynamic_plan import DynamicPlan, dynamic_setpoints, model_response
from usrt.csv_table import column_numbers, read_checked
from usrt.errors import InputError
from usrt.solution import WRENCH_COLUMNS

#: the target file's columns beside ``t``: the moment, N m, as solution.csv has it
MOMENT_COLUMNS = WRENCH_COLUMNS[3:]


@dataclass
class BodyMomentPlan:
    """``t`` (N,); ``q``, ``v``, ``a`` (N, nq): the planned joint motion; ``moment`` (N, 3):
    its body moment by the model; ``target`` (N, 3); ``status``: how the fit ended;
    ``converged``: it ended on its tolerance, not on its iteration limit."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    moment: np.ndarray
    target: np.ndarray
    status: str
    converged: bool

    @property
    def rms_error(self):
        """N m: the RMS over samples of the moment error's norm."""
        return rms_norm(self.moment - self.target)

    @property
    def relative_error(self):
        """The RMS error over the target's RMS norm."""
        return self.rms_error / rms_norm(self.target)


def rms_norm(x):
    return float(np.sqrt(np.mean(np.sum(np.asarray(x) ** 2, axis=1))))


def read_body_moment(path):
    """``(t, moment (N, 3))`` of a target file: ``t`` (s, increasing) and ``Mb_x, Mb_y,
    Mb_z`` (N m), as a solution.csv has them (which is a target file too).

    :raises InputError: naming the file, the column and the row of what is wrong."""
    _, _, _, cells = read_checked(path, ("t",) + MOMENT_COLUMNS)
    t = column_numbers(path, "t", cells["t"])
    moment = np.stack([column_numbers(path, name, cells[name]) for name in MOMENT_COLUMNS], axis=1)
    for name, values in (("t", t[:, None]), ("Mb", moment)):
        bad = np.flatnonzero(~np.isfinite(values).all(axis=1))
        if bad.size:
            raise InputError(f"{path}: row {bad[0] + 1}: {name} is empty or not finite")
    if len(t) < 4:
        raise InputError(f"{path}: {len(t)} rows; a body-moment target needs at least 4")
    steps = np.flatnonzero(np.diff(t) <= 0)
    if steps.size:
        raise InputError(f"{path}: row {steps[0] + 2}: t = {t[steps[0] + 1]:g} does not increase")
    return t, moment


def _segments(tail):
    """Per link, the index of its segment."""
    p = tail.params
    per = p.n_links // p.n_segments
    return np.arange(p.n_links) // per


def segment_angles_to_q(tail, angles):
    """q (N, nq) of segment angles (N, 2 n_segments): [phi_1..phi_K, theta_1..theta_K],
    every link of segment k at (phi_k, theta_k)."""
    k = tail.params.n_segments
    seg = _segments(tail)
    return np.concatenate([angles[:, :k][:, seg], angles[:, k:][:, seg]], axis=1)


def _derivatives(t, x):
    return np.gradient(x, t, axis=0)


def body_moment(tail, t, q, v=None):
    """(N, 3), N m: the body moment of the motion q (N, nq) at the times t, its velocity v
    (default q's gradient) and its acceleration v's gradient."""
    v = _derivatives(t, q) if v is None else v
    return tail.body_wrench(q, v, _derivatives(t, v))[:, 3:]


def plan_body_moment(tail, t, target, knot_s=0.05, angle_weight=3e-2, acceleration_weight=1e-3, max_iterations=50):
    """The motion whose body moment is ``target`` (N, 3), N m, at the times ``t`` (N,):
    a :class:`BodyMomentPlan`. ``knot_s``: the splines' knot spacing, s (what the motion
    can change at: shorter follows faster targets with larger accelerations);
    ``angle_weight``: N m per rad, the small cost of bending; ``acceleration_weight``: N m
    per rad/s^2, the small cost of the angles' acceleration (what keeps the splines' free
    ends from whipping); ``max_iterations``: of the fit (its status says when they ran out).

    :raises InputError: for samples that do not match, or fewer knots than the spline needs."""
    t = np.asarray(t, float)
    target = np.asarray(target, float)
    if target.shape != (len(t), 3):
        raise InputError(f"target: shape {target.shape}, expected ({len(t)}, 3) (Mb_x, Mb_y, Mb_z per sample)")
    if not knot_s > 0:
        raise InputError(f"knot_s must be > 0 s, got {knot_s!r}")
    degree = 3
    spans = max(1, int(np.ceil((t[-1] - t[0]) / knot_s)))
    inner = np.linspace(t[0], t[-1], spans + 1)
    knots = np.concatenate([[t[0]] * degree, inner, [t[-1]] * degree])
    basis = BSpline.design_matrix(np.clip(t, t[0], t[-1]), knots, degree).toarray()  # (N, K)
    n_coef = basis.shape[1]
    channels = 2 * tail.params.n_segments
    bound = tail.params.beta_lim / np.sqrt(2)
    weight = np.sqrt(angle_weight)
    curvature = acceleration_weight * np.gradient(np.gradient(basis, t, axis=0), t, axis=0)  # (N, K)

    def motion(c):
        angles = basis @ c.reshape(n_coef, channels)
        q = segment_angles_to_q(tail, angles)
        v = _derivatives(t, q)
        return q, v, _derivatives(t, v)

    def residual(c):
        q, v, a = motion(c)
        moment = tail.body_wrench(q, v, a)[:, 3:]
        return np.concatenate([(moment - target).ravel(), weight * c,
                               (curvature @ c.reshape(n_coef, channels)).ravel()])

    # a coefficient moves the samples in its spline's support, widened by the gradients'
    # stencil: coefficients whose supports do not meet are differenced together
    support = []
    for j in range(n_coef):
        rows = np.flatnonzero(basis[:, j] != 0)
        support.append((max(0, rows[0] - 2), min(len(t), rows[-1] + 3)))
    stride = next(k for k in range(1, n_coef + 1)
                  if all(support[j][1] <= support[j + k][0] for j in range(n_coef - k))) if n_coef > 1 else 1
    n = n_coef * channels
    step = 1e-6

    def jacobian(c):
        here = residual(c)
        J = np.zeros((len(here), n))
        rows = 3 * len(t) + n
        for ch in range(channels):  # the acceleration rows are linear in c
            J[rows + ch::channels, ch::channels] = curvature
        for ch in range(channels):
            for first in range(stride):
                columns = [j * channels + ch for j in range(first, n_coef, stride)]
                h = np.full(len(columns), step)
                h[c[columns] + step > bound] = -step  # stay inside the bounds
                trial = c.copy()
                trial[columns] += h
                change = residual(trial) - here
                for j, col, hj in zip(range(first, n_coef, stride), columns, h):
                    lo, hi = support[j]
                    J[3 * lo:3 * hi, col] = change[3 * lo:3 * hi] / hj
                    J[3 * len(t) + col, col] = weight
        return J

    c, status, converged = _levenberg_marquardt(residual, jacobian, np.zeros(n), bound, max_iterations)
    q, v, a = motion(c)
    return BodyMomentPlan(t=t, q=q, v=v, a=a, moment=tail.body_wrench(q, v, a)[:, 3:], target=target,
                          status=status, converged=converged)


def _levenberg_marquardt(residual, jacobian, c, bound, max_iterations, tolerance=1e-6):
    """Projected Levenberg-Marquardt on the normal equations (a few dozen unknowns: small
    dense solves, where a thread-pooled SVD of the tall Jacobian costs more than the whole
    fit on a busy machine). Returns (c, status, converged)."""
    r = residual(c)
    cost = r @ r
    mu = 1e-3
    for iteration in range(max_iterations):
        J = jacobian(c)
        A, g = J.T @ J, J.T @ r
        diagonal = np.maximum(np.diag(A), 1e-12)
        while True:
            trial = np.clip(c - np.linalg.solve(A + mu * np.diag(diagonal), g), -bound, bound)
            r_trial = residual(trial)
            cost_trial = r_trial @ r_trial
            if cost_trial < cost:
                mu = max(mu / 3, 1e-9)
                break
            mu *= 4
            if mu > 1e9:
                return c, f"no step lowers the residual (iteration {iteration})", True
        drop = (cost - cost_trial) / max(cost, 1e-300)
        c, r, cost = trial, r_trial, cost_trial
        if drop < tolerance:
            return c, f"converged: the residual's drop below {tolerance:g} (iteration {iteration + 1})", True
    return c, f"stopped after {max_iterations} iterations", False


def tracking_error(target_t, target, t, moment):
    """The achieved ``moment`` (M, 3) at times ``t`` against the target (N, 3) at
    ``target_t``, over the target's span: (RMS error norm N m, over the target's RMS norm),
    the target interpolated to the achieved samples."""
    inside = (t >= target_t[0] - 1e-9) & (t <= target_t[-1] + 1e-9)
    wanted = np.stack([np.interp(t[inside], target_t, target[:, i]) for i in range(3)], axis=1)
    error = rms_norm(moment[inside] - wanted)
    return error, error / rms_norm(wanted)


@dataclass
class BodyMomentTracking:
    """What :func:`body_moment_setpoints` makes: ``setpoints`` to stream (the model's
    tensions their torque feed-forward), the joint-space ``plan`` they come from, and
    ``model_moment`` (N, 3), the moment the tail on elastic cables exerts under them at
    the setpoints' times -- ``model_error``, its relative RMS error against the target:
    what the plan leaves to the tail's dynamics, before any drive."""

    setpoints: object
    plan: BodyMomentPlan
    model_moment: np.ndarray
    model_error: float


def body_moment_setpoints(tail, module, t, target, stiffness, damping=50.0, toe_tension=1.0, **plan_options):
    """The setpoints that make the tail exert ``target`` (N, 3), N m, at times ``t`` on the
    body: the joint motion planned for it at the module's cycle rate
    (:func:`plan_body_moment`), turned into cable commands by the static model (the cables'
    displacements along it, the static shapes and taut sets; the module's setpoints, slack
    margins and limits checked; each cable reeled in by its elongation under the static
    tension), and the tail on elastic cables
    (:func:`~usrt.control.dynamic_plan.model_response`, the dynamic feed-forward's model)
    run under them for the motors' tensions and the moment it makes.

    :raises InputError: for a plan beyond a motor's limits (SetpointLimitError) or a
        static shape that does not converge."""
    period = 1.0 / module.can.rate_hz
    t = np.asarray(t, float)
    cycles = t[0] + period * np.arange(int(np.floor((t[-1] - t[0]) / period + 1e-9)) + 1)
    wanted = np.stack([np.interp(cycles, t, np.asarray(target, float)[:, i]) for i in range(3)], axis=1)
    plan = plan_body_moment(tail, cycles, wanted, **plan_options)
    delta = np.array([tail.cable_displacements(x) for x in plan.q])
    static = tail.static_trajectory(delta)
    if not static.converged.all():
        raise InputError(f"body-moment plan: no static shape at t = {cycles[np.argmin(static.converged)]:.4g} s")
    tension = np.nan_to_num(static.T)
    sp = module.setpoints(*module.resample(cycles, delta, tension, static.taut))
    # each cable reeled in by its stretch under the static tension: the tail takes the static shape
    tension = np.array([[np.interp(sp.t, cycles, tension[:, j, k]) for k in range(tail.n_segments)]
                        for j in range(3)]).transpose(2, 0, 1)
    readings = CableReadings(module, tail.n_segments)
    u = np.array([readings.paid_out(p) for p in sp.position.astype(float)]) - \
        CableElasticity(stiffness, toe_tension).elongation(tension)
    q, T, pulled = model_response(tail, sp.t, u, stiffness, damping, toe_tension)
    moment = body_moment(tail, sp.t, q)
    streamed = dynamic_setpoints(module, DynamicPlan(sp.t, u, T, q, motor_tensions=pulled))
    return BodyMomentTracking(streamed, plan, moment, tracking_error(cycles, wanted, sp.t, moment)[1])
