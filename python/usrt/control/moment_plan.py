"""The tail motion whose dynamic body moment is a target: a Gauss-Newton fit on the
engine's dynamic model (the DAE on the fixed base, :meth:`usrt.Tail.simulate`; its
``body_wrench`` columns), not on the rigid kinematics.

The motion is parametrised as the segments' uniform bends -- each segment's phi and
theta, a cubic B-spline in time (``knot_s`` apart), held at rest for the spline's first
three coefficients so that the run starts from the static shape at rest -- which the engine
maps into the six cables' commands (each cable at the bend's displacement; which of them
pull is the dynamics' taut-set switching, as for the envelope's ``--motion joint``).
Only the target's named components are fitted; small costs pull the angles towards a rest
bend and keep their accelerations down for the freedom left. The sensitivities are finite
differences of whole runs: the dynamics are causal and their memory short (the tail's
slowest underdamped decay is about 0.15 s), so coefficients ``stride`` apart are perturbed
in the same run and each is credited with the change from the start of its support to
the start of the next one's. Levenberg-Marquardt steps re-use a Jacobian until they stop
paying, then it is formed again.

What the target asks beyond the tail is reported, never clipped silently: the plan's
residual, and :attr:`MomentPlan.binding`, the constraints at or beyond their limits
(``motor_limits.usage``: the motors' torque, speed, acceleration and position from the
commanded cables and the model's motor tensions, the joints' stops from the solved
shape; ``bound``: a spline coefficient held at its stop)."""

from dataclasses import dataclass, field
from typing import List, Optional, Tuple

import numpy as np
from scipy.interpolate import BSpline

from usrt import _core
from usrt.capability import motor_limits
from usrt.errors import InputError, SimulationError

REST_DEG = 8.0      # the default rest bend: every segment's phi, up (away from the taut-set switches of the straight tail)
HELD = 3            # the splines' first coefficients held equal: the motion starts at rest


@dataclass
class Binding:
    """A constraint at or beyond its limit: ``kind`` (torque, speed, acceleration,
    position, stop, bound), ``where`` (a motor's name, ``joint N``, ``segment K phi``),
    ``t_from``/``t_to`` (s), ``fraction`` (the largest value over the limit)."""

    kind: str
    where: str
    t_from: float
    t_to: float
    fraction: float

    def __str__(self):
        return f"{self.kind} at {self.where}, t = {self.t_from:.3f}..{self.t_to:.3f} s ({100 * self.fraction:.0f} % of its limit)"


@dataclass
class MomentPlan:
    """``t`` (N,); ``components``: the fitted indices of (Mb_x, Mb_y, Mb_z); ``target`` (N, 3)
    (NaN where not named); ``angles`` (N, 2 n_segments): the commanded segment bends
    [phi_1..phi_K, theta_1..theta_K]; ``q_des`` (N, nq) the same per joint; ``delta``
    (N, 3, n_segments): the commanded cable displacements; the dynamic solution under them:
    ``q``, ``v``, ``vdot`` (N, nq), ``T`` and ``motor_tensions`` (N, 3, n_segments), ``taut``
    (its taut sets), ``moment`` (N, 3); ``status``; ``converged``: ended on its tolerance;
    ``binding``: :class:`Binding` list; ``simulations``: runs of the model it took."""

    t: np.ndarray
    components: Tuple[int, ...]
    target: np.ndarray
    angles: np.ndarray
    q_des: np.ndarray
    delta: np.ndarray
    q: np.ndarray
    v: np.ndarray
    vdot: np.ndarray
    T: np.ndarray
    motor_tensions: np.ndarray
    taut: list
    moment: np.ndarray
    status: str
    converged: bool
    binding: List[Binding] = field(default_factory=list)
    simulations: int = 0

    @property
    def rms_error(self):
        """N m: the RMS over samples of the named components' error norm."""
        return rms_norm((self.moment - self.target)[:, list(self.components)])

    @property
    def relative_error(self):
        """The RMS error over the named components' RMS norm."""
        return self.rms_error / rms_norm(self.target[:, list(self.components)])

    def feasible(self, tolerance=0.10):
        """Within ``tolerance`` of the target's RMS, and no limit reached."""
        return self.relative_error <= tolerance and not self.binding


def rms_norm(x):
    x = np.asarray(x, float)
    return float(np.sqrt(np.mean(np.sum(x ** 2, axis=1))))


class _Motion:
    """The spline parametrisation: free coefficients z (n_free, channels) -> segment angles."""

    def __init__(self, tail, t, knot_s):
        p = tail.params
        self.n_links, self.n_segments = p.n_links, p.n_segments
        self.channels = 2 * p.n_segments
        spans = max(1, int(np.ceil((t[-1] - t[0]) / knot_s - 1e-9)))
        inner = np.linspace(t[0], t[-1], spans + 1)
        knots = np.concatenate([[t[0]] * 3, inner, [t[-1]] * 3])
        self.basis = BSpline.design_matrix(np.clip(t, t[0], t[-1]), knots, 3).toarray()
        self.acceleration = np.gradient(np.gradient(self.basis, t, axis=0), t, axis=0)
        self.n_coef = self.basis.shape[1]
        if self.n_coef <= HELD:
            raise InputError(f"knot_s = {knot_s:g} s leaves {self.n_coef} spline coefficients over "
                             f"{t[-1] - t[0]:g} s; a plan needs more than {HELD}")
        self.n_free = self.n_coef - HELD + 1
        # the sample at which each free coefficient starts to act
        first = [int(np.flatnonzero(self.basis[:, j])[0]) for j in range(self.n_coef)]
        self.starts = np.array([0] + first[HELD:])

    def coefficients(self, z):
        z = z.reshape(self.n_free, self.channels)
        return np.vstack([np.repeat(z[:1], HELD - 1, axis=0), z])

    def angles(self, z):
        return self.basis @ self.coefficients(z)

    def q(self, angles):
        return _per_joint(angles, self.n_links, self.n_segments)


def _per_joint(angles, n_links, n_segments):
    seg = np.arange(n_links) // (n_links // n_segments)
    return np.concatenate([angles[:, :n_segments][:, seg], angles[:, n_segments:][:, seg]], axis=1)


def segment_angles_to_q(tail, angles):
    """q (N, nq) of segment angles (N, 2 n_segments): [phi_1..phi_K, theta_1..theta_K],
    every link of segment k at (phi_k, theta_k)."""
    return _per_joint(np.asarray(angles, float), tail.params.n_links, tail.params.n_segments)


def rest_angles(n_segments, rest_deg=REST_DEG):
    """The default rest bend: every segment's phi at ``rest_deg`` (up), theta 0."""
    return np.r_[np.full(n_segments, np.radians(rest_deg)), np.zeros(n_segments)]


def plan_moment(tail, t, target, components=(0, 1, 2), module=None, rest=None, knot_s=0.1, memory_s=0.3,
                angle_weight=1e-3, acceleration_weight=1e-3, phi_floor=np.radians(4.0), max_iterations=20, tolerance=1e-4,
                step=1e-3, options=None):
    """The commanded segment bends whose dynamic solution's body moment is ``target``
    (N, 3), N m, in its ``components`` (indices of Mb_x, Mb_y, Mb_z; the others are free
    and may be NaN), at the times ``t`` (N,): a :class:`MomentPlan`.

    ``module``: an :class:`~usrt.control.ActuationModule` whose motor limits are checked
    (None: the stops only); ``rest`` (2 n_segments,) rad: the bend the angle cost pulls
    towards and the first guess (default :func:`rest_angles`); ``knot_s``: the splines'
    knot spacing, s; ``memory_s``: how long a change of command is taken to act, s (the
    Jacobian's causal window); ``angle_weight``: N m per rad; ``acceleration_weight``: N m
    per rad/s^2; ``max_iterations``: Levenberg-Marquardt steps; ``tolerance``: the relative
    drop of the cost at which the fit ends; ``step``: rad, the finite differences';
    ``phi_floor``: rad, the least upward bend of every segment (default 4 deg: the
    straight tail's taut sets switch at every crossing, which the fit's differences cannot
    follow; None: down to the stop); ``options``: :class:`usrt.SimulationOptions` of the
    runs.

    :raises InputError: for samples that do not match, no named component, a named
        component that is not finite, or too few knots; :raises usrt.SimulationError: when
        the dynamic model fails on the rest bend itself (a step that fails is refused, the
        fit goes on)."""
    t = np.asarray(t, float)
    target = np.asarray(target, float)
    components = tuple(sorted(set(int(c) for c in components)))
    if target.shape != (len(t), 3):
        raise InputError(f"target: shape {target.shape}, expected ({len(t)}, 3) (Mb_x, Mb_y, Mb_z per sample)")
    if not components or any(c not in (0, 1, 2) for c in components):
        raise InputError(f"components: expected indices among 0, 1, 2 (Mb_x, Mb_y, Mb_z), got {components!r}")
    if not np.isfinite(target[:, list(components)]).all():
        raise InputError("target: a named component is not finite")
    if not knot_s > 0:
        raise InputError(f"knot_s must be > 0 s, got {knot_s!r}")
    motion = _Motion(tail, t, knot_s)
    rest = rest_angles(tail.params.n_segments) if rest is None else np.asarray(rest, float)
    if rest.shape != (motion.channels,) or not np.isfinite(rest).all():
        raise InputError(f"rest: expected {motion.channels} finite angles (phi_1..phi_K, theta_1..theta_K), rad")
    bound = tail.params.beta_lim / np.sqrt(2)
    k = tail.params.n_segments
    floor = -bound if phi_floor is None else min(float(phi_floor), bound)
    lo = np.tile(np.r_[np.full(k, floor), np.full(k, -bound)], motion.n_free)
    hi = np.full_like(lo, bound)
    wanted = target[:, list(components)]
    n = motion.n_free * motion.channels
    weight = np.sqrt(angle_weight)
    counter = [0]

    def run(z):
        counter[0] += 1
        q_des = motion.q(motion.angles(z))
        try:
            return tail.simulate(_core.Trajectory(t, q_des=q_des), t, options=options)
        except SimulationError:
            return None

    def residual(z, res):
        c = motion.coefficients(z)
        moment = np.full((len(t), len(components)), 1e3) if res is None else res.body_wrench[:, 3:][:, list(components)]
        return np.concatenate([(moment - wanted).ravel(), weight * (c - rest).ravel(),
                               acceleration_weight * (motion.acceleration @ c).ravel()])

    rows = len(t) * len(components)
    stride = max(1, int(np.ceil(memory_s / knot_s)) + 4)  # a coefficient's support spans four knots

    def jacobian(z, here):
        J = np.zeros((len(here), n))
        for ch in range(motion.channels):
            for first in range(min(stride, motion.n_free)):
                free = list(range(first, motion.n_free, stride))
                columns = [j * motion.channels + ch for j in free]
                h = np.where(z[columns] + step > hi[columns], -step, step)
                trial = z.copy()
                trial[columns] += h
                res = run(trial)
                if res is None:
                    continue
                change = residual(trial, res) - here
                for i, (j, col, hj) in enumerate(zip(free, columns, h)):
                    first_row = motion.starts[j] * len(components)
                    end_row = (motion.starts[free[i + 1]] if i + 1 < len(free) else len(t)) * len(components)
                    J[first_row:end_row, col] = change[first_row:end_row] / hj
                    J[rows:, col] = change[rows:] / hj  # the costs: linear in z, exact
        return J

    z = np.clip(np.tile(rest, motion.n_free), lo, hi)
    counter[0] += 1  # the rest bend's run: a failure there is the plan's, raised
    res = tail.simulate(_core.Trajectory(t, q_des=motion.q(motion.angles(z))), t, options=options)
    r = residual(z, res)
    cost = r @ r
    mu, J, fresh = 1e-3, None, False
    status, converged = f"stopped after {max_iterations} iterations", False
    for iteration in range(max_iterations):
        if J is None:
            J, fresh = jacobian(z, r), True
        A, g = J.T @ J, J.T @ r
        diagonal = np.maximum(np.diag(A), 1e-12)
        trial = np.clip(z - np.linalg.solve(A + mu * np.diag(diagonal), g), lo, hi)
        trial_res = run(trial)
        r_trial = residual(trial, trial_res)
        cost_trial = r_trial @ r_trial
        if trial_res is not None and cost_trial < cost:
            drop = (cost - cost_trial) / cost
            z, res, r, cost = trial, trial_res, r_trial, cost_trial
            mu, fresh = max(mu / 3, 1e-9), False
            if drop < tolerance:
                status, converged = f"converged: the cost's drop below {tolerance:g} (iteration {iteration + 1})", True
                break
            if drop < 0.3:
                J = None  # a step that pays little: the Jacobian has aged
        elif fresh:
            mu *= 10
            if mu > 1e6:
                status, converged = f"no step lowers the cost (iteration {iteration + 1})", True
                break
        else:
            J = None
    angles = motion.angles(z)
    q_des = motion.q(angles)
    plan = MomentPlan(t=t, components=components, target=np.where(np.isin(np.arange(3), components), target, np.nan),
                      angles=angles, q_des=q_des, delta=np.array([tail.cable_displacements(x) for x in q_des]),
                      q=np.asarray(res.q), v=np.asarray(res.v), vdot=np.asarray(res.vdot), T=np.asarray(res.T),
                      motor_tensions=np.asarray(res.motor_tensions), taut=list(res.taut),
                      moment=np.asarray(res.body_wrench)[:, 3:], status=status, converged=converged,
                      simulations=counter[0])
    plan.binding = limits_reached(tail, module, plan, motion.coefficients(z), bound)
    return plan


def limits_reached(tail, module, plan, coefficients, bound):
    """The constraints a plan reaches: per kind and place, the span of samples at or
    beyond the limit (the stops: at 99.9 % of beta_lim, as the solver holds them; a
    coefficient at its bound: where its channel's bend is within 0.1 % of it) and the
    largest fraction."""
    t = plan.t
    out = []

    def spans(kind, where, fraction, level=1.0):
        idx = np.flatnonzero(fraction >= level)
        if idx.size:
            out.append(Binding(kind, where, float(t[idx[0]]), float(t[idx[-1]]), float(fraction.max())))

    beta = motor_limits.bend_angles(plan.q, tail.params.n_links)
    for i in range(beta.shape[1]):
        spans("stop", f"joint {i + 1}", beta[:, i] / tail.params.beta_lim, 0.999)
    k = tail.params.n_segments
    names = [f"segment {s + 1} phi" for s in range(k)] + [f"segment {s + 1} theta" for s in range(k)]
    for ch in np.flatnonzero((np.abs(coefficients) >= bound * (1 - 1e-9)).any(axis=0)):
        spans("bound", names[ch], np.abs(plan.angles[:, ch]) / bound, 0.999)
    if module is not None:
        rate = np.gradient(plan.delta, t, axis=0)
        used = motor_limits.motor_fractions(module, plan.delta, rate, np.gradient(rate, t, axis=0),
                                            plan.motor_tensions)
        for kind, (fraction, *_) in used.items():
            for i, m in enumerate(module.motors):
                spans(kind, m.name, fraction[:, i])
    return out
