"""The tail motion whose dynamic body moment is a target: a Gauss-Newton fit on the
engine's dynamic model (the DAE on the fixed base, :meth:`usrt.Tail.simulate`; its
``body_wrench`` columns), not on the rigid kinematics.

The motion is parametrised as the segments' uniform bends -- each segment's phi and
theta, a cubic B-spline in time (``knot_s`` apart), held at rest for the spline's first
three coefficients so that the run starts from the static shape at rest -- which the engine
maps into the six cables' commands (each cable at the bend's displacement; which of them
pull is the dynamics' taut-set switching, as for the envelope's ``--motion joint``).
Only the target's named components are fitted; small costs pull the angles towards a rest
bend and keep their accelerations down for the freedom left.

A target seldom ends at rest (a swing that ends at zero moment ends at full speed), and
where the plan ends the drives hold their last setpoint. So the plan runs on for a settle
window of ``settle_s`` after the target's last sample. There the moment is not fitted: the
same spline (C2: its accelerations continuous) brings the bends to the rest bend, its last
four coefficients fixed there (its last knot span is the rest bend held, at zero velocity
and acceleration), and a cost on the joints' velocities, growing over the window, brings
the tail itself to rest, not only its commands. The plan's errors are over the target's
span alone.

The sensitivities are finite differences of whole runs: the dynamics are causal and their
memory short (the tail's slowest underdamped decay is about 0.15 s), so coefficients
``stride`` apart are perturbed
in the same run and each is credited with the change from the start of its support to
the start of the next one's (the costs' rows, linear in the coefficients, are exact; a
run that fails is run again the other way, and columns whose runs fail both ways are left
zero and counted in the status). Levenberg-Marquardt steps re-use a Jacobian until they
stop paying, then it is formed again; a fit that stalls short of its tolerance is not
``converged``.

What the target asks beyond the tail is reported, never clipped silently: the plan's
residual, and :attr:`MomentPlan.binding`, the constraints at or beyond their limits
(``motor_limits.usage``: the motors' torque, speed, acceleration and position from the
commanded cables and the model's motor tensions, the joints' stops from the solved
shape; ``bound``: a spline coefficient held at its stop)."""

from dataclasses import dataclass, field
from typing import List, Tuple

import numpy as np
from scipy.interpolate import BSpline

from usrt import _core
from usrt.blas_threads import small_solves
from usrt.capability import motor_limits
from usrt.errors import InputError, SimulationError

REST_DEG = 8.0      # the default rest bend: every segment's phi, up (away from the taut-set switches of the straight tail)
HELD = 3            # the splines' first coefficients held equal: the motion starts at rest
END_HELD = 4        # the splines' last coefficients fixed at the rest bend: the last span held at rest
#: s, the default settle window: a swing stopped with moments of the target's size (about
#: half a 1 Hz period) and the ring-down after it (the tail's slowest underdamped decay is
#: about 0.15 s) -- the default motors stop from their speed limit at their acceleration
#: limit in 0.03 s, so the tail, not the motors, sets it
SETTLE_S = 1.0


@dataclass
class Binding:
    """A constraint at or beyond its limit: ``kind`` (torque, speed, acceleration,
    position, stop, bound), ``where`` (a motor's name, ``joint N``, ``segment K phi``),
    ``t_from``/``t_to`` (s), ``fraction`` (the largest value over the limit); ``source``:
    what reaches it, ``"plan"`` (the plan's cables and solved shape) or ``"elastic
    commands"`` (the commands streamed for the tail on elastic cables,
    :func:`usrt.control.body_moment.elastic_setpoints`)."""

    kind: str
    where: str
    t_from: float
    t_to: float
    fraction: float
    source: str = "plan"

    def __str__(self):
        by = "" if self.source == "plan" else f" in the {self.source}"
        return (f"{self.kind} at {self.where}{by}, t = {self.t_from:.3f}..{self.t_to:.3f} s "
                f"({100 * self.fraction:.0f} % of its limit)")


@dataclass
class MomentPlan:
    """``t`` (N,): the target's samples then the settle window's; ``target_end`` (s): the
    target's last sample (after it, the settle window: no target); ``components``: the
    fitted indices of (Mb_x, Mb_y, Mb_z); ``target`` (N, 3) (NaN where not named, and in
    the settle window); ``angles`` (N, 2 n_segments): the commanded segment bends
    [phi_1..phi_K, theta_1..theta_K]; ``q_des`` (N, nq) the same per joint; ``delta``
    (N, 3, n_segments): the commanded cable displacements; the dynamic solution under them:
    ``q``, ``v``, ``vdot`` (N, nq), ``T`` and ``motor_tensions`` (N, 3, n_segments), ``taut``
    (its taut sets), ``moment`` (N, 3); ``status``; ``converged``: ended on its tolerance;
    ``binding``: :class:`Binding` list; ``simulations``: runs of the model it took."""

    t: np.ndarray
    target_end: float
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
    def in_target(self):
        """(N,) bool: the samples of the target's span (not the settle window's)."""
        return self.t <= self.target_end + 1e-9

    @property
    def rms_error(self):
        """N m: the RMS over the target's samples of the named components' error norm."""
        inside, c = self.in_target, list(self.components)
        return rms_norm((self.moment[inside] - self.target[inside])[:, c])

    @property
    def target_rms(self):
        """N m: the RMS over the target's samples of the named components' norm (> 0: a
        zero target is refused)."""
        return rms_norm(self.target[self.in_target][:, list(self.components)])

    @property
    def relative_error(self):
        """The RMS error over the named components' RMS norm."""
        return self.rms_error / self.target_rms

    def feasible(self, tolerance=0.10):
        """Within ``tolerance`` of the target's RMS, and no limit reached."""
        return within(self.relative_error, tolerance) and not self.binding


def within(relative_error, tolerance):
    """A relative error within ``tolerance`` (NaN is not)."""
    return bool(relative_error <= tolerance)


def rms_norm(x):
    x = np.asarray(x, float)
    return float(np.sqrt(np.mean(np.sum(x ** 2, axis=1))))


class _Motion:
    """The spline parametrisation: free coefficients z (n_free, channels) -> segment angles;
    the first coefficient repeated HELD times, then the free ones, then the ``end`` bend
    (channels,) END_HELD times."""

    def __init__(self, tail, t, knot_s, end):
        p = tail.params
        self.n_links, self.n_segments = p.n_links, p.n_segments
        self.channels = 2 * p.n_segments
        self.end = end
        spans = max(1, int(np.ceil((t[-1] - t[0]) / knot_s - 1e-9)))
        inner = np.linspace(t[0], t[-1], spans + 1)
        knots = np.concatenate([[t[0]] * 3, inner, [t[-1]] * 3])
        self.basis = BSpline.design_matrix(np.clip(t, t[0], t[-1]), knots, 3).toarray()
        self.acceleration = np.gradient(np.gradient(self.basis, t, axis=0), t, axis=0)
        self.n_coef = self.basis.shape[1]
        if self.n_coef <= HELD + END_HELD:
            raise InputError(f"knot_s = {knot_s:g} s leaves {self.n_coef} spline coefficients over "
                             f"{t[-1] - t[0]:g} s; a plan needs more than {HELD + END_HELD}")
        self.n_free = self.n_coef - HELD + 1 - END_HELD
        # the sample at which each free coefficient starts to act
        first = [int(np.flatnonzero(self.basis[:, j])[0]) for j in range(self.n_coef)]
        self.starts = np.array([0] + first[HELD:self.n_coef - END_HELD])

        # the coefficients are linear in z: c (n_coef, channels) = free_map @ z (n_free, channels) + the end's
        self.free_map = np.zeros((self.n_coef, self.n_free))
        self.free_map[:HELD, 0] = 1.0
        self.free_map[HELD:self.n_coef - END_HELD, 1:] = np.eye(self.n_free - 1)

    def coefficients(self, z):
        z = z.reshape(self.n_free, self.channels)
        return np.vstack([np.repeat(z[:1], HELD - 1, axis=0), z, np.repeat(self.end[None], END_HELD, axis=0)])

    def angles(self, z):
        return self.basis @ self.coefficients(z)

    def costs(self, c, rest, angle_weight, acceleration_weight):
        """The regularisation rows of coefficients c: the angles' pull to ``rest``, their accelerations."""
        return np.concatenate([np.sqrt(angle_weight) * (c - rest).ravel(),
                               acceleration_weight * (self.acceleration @ c).ravel()])

    def costs_jacobian(self, angle_weight, acceleration_weight):
        """d :meth:`costs` / dz, exact: the costs are linear in z (per channel, the same map)."""
        one = np.eye(self.channels)
        return np.vstack([np.sqrt(angle_weight) * np.kron(self.free_map, one),
                          acceleration_weight * np.kron(self.acceleration @ self.free_map, one)])


def segment_angles_to_q(tail, angles):
    """q (N, nq) of segment angles (N, 2 n_segments): [phi_1..phi_K, theta_1..theta_K],
    every link of segment k at (phi_k, theta_k)."""
    angles = np.asarray(angles, float)
    n_links, k = tail.params.n_links, tail.params.n_segments
    seg = np.arange(n_links) // (n_links // k)
    return np.concatenate([angles[:, :k][:, seg], angles[:, k:][:, seg]], axis=1)


def rest_angles(n_segments, rest_deg=REST_DEG):
    """The default rest bend: every segment's phi at ``rest_deg`` (up), theta 0."""
    return np.r_[np.full(n_segments, np.radians(rest_deg)), np.zeros(n_segments)]


def plan_moment(tail, t, target, components=(0, 1, 2), module=None, rest=None, knot_s=0.1, settle_s=None,
                memory_s=0.3, settle_weight=0.3, angle_weight=1e-3, acceleration_weight=1e-3,
                phi_floor=np.radians(4.0), max_iterations=20, tolerance=1e-4, step=1e-3, options=None):
    """The commanded segment bends whose dynamic solution's body moment is ``target``
    (N, 3), N m, in its ``components`` (indices of Mb_x, Mb_y, Mb_z; the others are free
    and may be NaN), at the times ``t`` (N,), then brought to rest over ``settle_s``: a
    :class:`MomentPlan` at ``t`` and the settle window's samples (``t``'s last spacing).

    ``module``: an :class:`~usrt.control.ActuationModule` whose motor limits are checked
    (None: the stops only); ``rest`` (2 n_segments,) rad: the bend the angle cost pulls
    towards, the first guess and where the motion ends (default :func:`rest_angles`);
    ``knot_s``: the splines' knot spacing, s; ``settle_s``: the settle window after the
    target, s (default :data:`SETTLE_S`, or two knots if longer; at least two knots);
    ``memory_s``: how long a change of command is taken to act, s (the Jacobian's causal
    window); ``settle_weight``: N m per rad/s, the joints' velocities' cost at the settle
    window's end (growing from zero at the target's end as the time's square);
    ``angle_weight``: N m per rad; ``acceleration_weight``: N m per rad/s^2;
    ``max_iterations``: Levenberg-Marquardt steps; ``tolerance``: the relative drop of the
    cost at which the fit ends; ``step``: rad, the finite differences';
    ``phi_floor``: rad, the least upward bend of every segment (default 4 deg: the
    straight tail's taut sets switch at every crossing, which the fit's differences cannot
    follow; None: down to the stop); ``options``: :class:`usrt.SimulationOptions` of the
    runs.

    :raises InputError: for samples that do not match, no named component, a named
        component that is not finite, a target of zero in every named component, too few
        knots, or a settle window under two knots;
        :raises usrt.SimulationError: when
        the dynamic model fails on the rest bend itself (a step that fails is refused, the
        fit goes on)."""
    with small_solves():  # a few hundred coefficients: BLAS threads only spin (usrt.blas_threads)
        return _fitted(tail, t, target, components, module, rest, knot_s, settle_s, memory_s, settle_weight,
                       angle_weight, acceleration_weight, phi_floor, max_iterations, tolerance, step, options)


def _fitted(tail, t, target, components, module, rest, knot_s, settle_s, memory_s, settle_weight, angle_weight,
            acceleration_weight, phi_floor, max_iterations, tolerance, step, options):
    t = np.asarray(t, float)
    target = np.asarray(target, float)
    components = tuple(sorted(set(int(c) for c in components)))
    if target.shape != (len(t), 3):
        raise InputError(f"target: shape {target.shape}, expected ({len(t)}, 3) (Mb_x, Mb_y, Mb_z per sample)")
    if not components or any(c not in (0, 1, 2) for c in components):
        raise InputError(f"components: expected indices among 0, 1, 2 (Mb_x, Mb_y, Mb_z), got {components!r}")
    if not np.isfinite(target[:, list(components)]).all():
        raise InputError("target: a named component is not finite")
    if not np.any(target[:, list(components)]):
        raise InputError(f"target: zero in every named component ({', '.join('Mb_' + 'xyz'[c] for c in components)}): "
                         "no moment to track (its relative error has no scale)")
    if not knot_s > 0:
        raise InputError(f"knot_s must be > 0 s, got {knot_s!r}")
    if len(t) < 2 or not (np.diff(t) > 0).all():
        raise InputError(f"t: expected at least 2 increasing samples, got {len(t)}")
    if settle_s is None:
        settle_s = max(SETTLE_S, 2 * knot_s)
    if not (np.isfinite(settle_s) and settle_s >= 2 * knot_s - 1e-9):
        raise InputError(f"settle_s = {settle_s!r} s: the settle window must span at least two knots "
                         f"(2 knot_s = {2 * knot_s:g} s)")
    channels = 2 * tail.params.n_segments
    rest = rest_angles(tail.params.n_segments) if rest is None else np.asarray(rest, float)
    if rest.shape != (channels,) or not np.isfinite(rest).all():
        raise InputError(f"rest: expected {channels} finite angles (phi_1..phi_K, theta_1..theta_K), rad")
    n_target = len(t)
    target_end = float(t[-1])
    dt = t[-1] - t[-2]
    t = np.concatenate([t, target_end + dt * np.arange(1, int(np.ceil(settle_s / dt - 1e-9)) + 1)])
    motion = _Motion(tail, t, knot_s, rest)
    bound = tail.params.beta_lim / np.sqrt(2)
    k = tail.params.n_segments
    floor = -bound if phi_floor is None else min(float(phi_floor), bound)
    lo = np.tile(np.r_[np.full(k, floor), np.full(k, -bound)], motion.n_free)
    hi = np.full_like(lo, bound)
    wanted = target[:, list(components)]  # the target's samples alone: the settle window's are not fitted
    n = motion.n_free * motion.channels
    counter = [0]

    def run(z):
        counter[0] += 1
        q_des = segment_angles_to_q(tail, motion.angles(z))
        try:
            return tail.simulate(_core.Trajectory(t, q_des=q_des), t, options=options)
        except SimulationError:
            return None

    def residual(z, res):
        c = motion.coefficients(z)
        if res is None:
            moment, still = np.full((n_target, len(components)), 1e3), np.full((len(t) - n_target, nq), 1e3)
        else:
            moment = res.body_wrench[:n_target, 3:][:, list(components)]
            still = ramp[:, None] * np.asarray(res.v)[n_target:]
        return np.concatenate([(moment - wanted).ravel(), still.ravel(),
                               motion.costs(c, rest, angle_weight, acceleration_weight)])

    nq = 2 * tail.params.n_links
    # the velocities' cost grows over the settle window: the tail leaves the target with the momentum it needs
    ramp = settle_weight * ((t[n_target:] - target_end) / (t[-1] - target_end)) ** 2

    def row(sample):  # the first residual row of a sample: the moment's in the target, the velocities' after it
        return min(sample, n_target) * len(components) + max(sample - n_target, 0) * nq

    rows = row(len(t))
    stride = max(1, int(np.ceil(memory_s / knot_s)) + 4)  # a coefficient's support spans four knots

    costs_jacobian = motion.costs_jacobian(angle_weight, acceleration_weight)

    def jacobian(z, here):
        """J, and how many columns were left zero by runs that failed both ways. The
        costs' rows are exact; the dynamics' (the moment's, the settle window's velocities')
        are differences, each column credited with its causal window of its run."""
        J = np.zeros((len(here), n))
        J[rows:] = costs_jacobian
        failed = 0
        for ch in range(motion.channels):
            for first in range(min(stride, motion.n_free)):
                free = list(range(first, motion.n_free, stride))
                columns = [j * motion.channels + ch for j in free]
                h = np.where(z[columns] + step > hi[columns], -step, step)
                for h in (h, -h):  # a run that fails: once more the other way
                    trial = np.clip(z + np.bincount(columns, h, n), lo, hi)
                    res = run(trial)
                    if res is not None:
                        break
                else:
                    failed += len(columns)
                    continue
                h = (trial - z)[columns]
                change = residual(trial, res) - here
                for i, (j, col, hj) in enumerate(zip(free, columns, h)):
                    if hj == 0:
                        continue
                    first_row = row(motion.starts[j])
                    end_row = row(motion.starts[free[i + 1]]) if i + 1 < len(free) else rows
                    J[first_row:end_row, col] = change[first_row:end_row] / hj
        return J, failed

    z = np.clip(np.tile(rest, motion.n_free), lo, hi)
    counter[0] += 1  # the rest bend's run: a failure there is the plan's, raised
    res = tail.simulate(_core.Trajectory(t, q_des=segment_angles_to_q(tail, motion.angles(z))), t, options=options)
    r = residual(z, res)
    cost = r @ r
    mu, J, fresh, failed = 1e-3, None, False, []
    status, converged = f"stopped after {max_iterations} iterations", False
    for iteration in range(max_iterations):
        if J is None:
            J, lost = jacobian(z, r)
            fresh = True
            failed.append(lost)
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
                status = f"stalled: no step lowers the cost (iteration {iteration + 1}), short of the tolerance"
                break
        else:
            J = None
    if any(failed):
        status += (f"; {sum(failed)} of {n * len(failed)} Jacobian columns left zero over {len(failed)} Jacobians "
                   "(their runs failed both ways)")
    angles = motion.angles(z)
    q_des = segment_angles_to_q(tail, angles)
    named = np.where(np.isin(np.arange(3), components), target, np.nan)
    plan = MomentPlan(t=t, target_end=target_end, components=components,
                      target=np.vstack([named, np.full((len(t) - n_target, 3), np.nan)]),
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
    beta = motor_limits.bend_angles(plan.q, tail.params.n_links)
    for i in range(beta.shape[1]):
        out += spans(t, "stop", f"joint {i + 1}", beta[:, i] / tail.params.beta_lim, 0.999)
    k = tail.params.n_segments
    names = [f"segment {s + 1} phi" for s in range(k)] + [f"segment {s + 1} theta" for s in range(k)]
    for ch in np.flatnonzero((np.abs(coefficients) >= bound * (1 - 1e-9)).any(axis=0)):
        out += spans(t, "bound", names[ch], np.abs(plan.angles[:, ch]) / bound, 0.999)
    if module is not None:
        out += motor_limits_reached(module, t, plan.delta, plan.motor_tensions)
    return out


def motor_limits_reached(module, t, delta, motor_T, source="plan"):
    """The motors' limits (torque, speed, acceleration, position) that cable commands
    ``delta`` (N, 3, n_segments), m, at times ``t`` reach, with the motors pulling
    ``motor_T`` (N): a :class:`Binding` per kind and motor, rates by differences in time."""
    rate = np.gradient(delta, t, axis=0)
    used = motor_limits.motor_fractions(module, delta, rate, np.gradient(rate, t, axis=0), motor_T)
    out = []
    for kind, (fraction, *_) in used.items():
        for i, m in enumerate(module.motors):
            out += spans(t, kind, m.name, fraction[:, i], source=source)
    return out


def spans(t, kind, where, fraction, level=1.0, source="plan"):
    """``[Binding]`` from the first to the last sample of ``fraction`` at or beyond
    ``level``, with its largest fraction; ``[]`` when none is."""
    idx = np.flatnonzero(fraction >= level)
    if not idx.size:
        return []
    return [Binding(kind, where, float(t[idx[0]]), float(t[idx[-1]]), float(fraction.max()), source)]
