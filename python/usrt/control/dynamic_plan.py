"""Feed-forward from the dynamic model: the cable commands under which the tail's dynamics
carry the tip along the planned path, and the tensions they load the motors with.

The static plan commands each cable's static displacement; the tail, with inertia and on
elastic cables, lags and swings off it (over the reference sweep the engine's own dynamic
model ends tens of millimetres from the planned tip). :func:`plan_dynamic_feed_forward`
learns the commands offline, before anything is streamed, by iterating on the model
(iterative learning control): the tail behind elastic cables (:class:`usrt.ElasticPlant`
with the module's ``[control] cable_stiffness``, as the cables of the DAE as their
stiffness grows) is run over the whole plan at the cycle rate; at every sample the tip's
error a few cycles later (``lead``: the model's lag from command to tip) asks for a
cable change through the statics' sensitivity
(:meth:`~usrt.control.shape_feedback.ShapeFeedback.cable_step`, the taut set the model's
own), smoothed without phase over ``smoothing`` samples and added at ``gain`` (halved
until the commands stay within the motors' limits, at most six times). The best iterate
within the motors' limits (position, speed, acceleration, torque) is kept; its motor
tensions are the torque feed-forward: with cable friction in the routing holes
(``mu_cable > 0``) the model's tie-off tensions through the holes' capstan gain at its
cable rates (what the motors pull), the tie-off tensions themselves without.
"""

from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

import usrt
from usrt.control.actuation_module import SetpointLimitError
from usrt.errors import InputError

HOLD_CYCLES = 40  # the model held at the first command before the plan: at rest, as after the approach


@dataclass
class DynamicPlan:
    """t (N,); u (N, 3, n_segments): the cable commands (m paid out); T (N, 3,
    n_segments): the model's tie-off tensions under them, N; q (N, nq): its shape;
    ``tip_rms``: the model's tip error against the plan, m, per iteration (the first: the
    commands it started from); ``best``: the iteration kept; ``motor_tensions`` (N, 3,
    n_segments), N: what the motors pull (None: T, a model without friction)."""

    t: np.ndarray
    u: np.ndarray
    T: np.ndarray
    q: np.ndarray
    tip_rms: List[float] = field(default_factory=list)
    best: int = 0
    motor_tensions: Optional[np.ndarray] = None

    def pulled(self):
        """(N, 3, n_segments) N: the tensions the motors hold, the torque feed-forward's."""
        return self.T if self.motor_tensions is None else self.motor_tensions

    def taut(self):
        """Per sample, the cables the model has taut, as a static solution's taut sets."""
        return [tuple(tuple(j + 1 for j in range(3) if T[j, k] > 0) for k in range(T.shape[1])) for T in self.T]


def model_response(tail, t, u, stiffness, damping, toe_tension=1.0):
    """The tail behind elastic cables paid out by u (N, 3, n_segments) at the times t,
    from rest at the static shape of u[0] (held HOLD_CYCLES periods first): (q, T, T_motor)
    at t, T the tie-off tensions and T_motor what the motors pull (T itself without
    friction)."""
    period = t[1] - t[0]
    first = tail.solve_static(u[0])
    if not first.converged:
        raise usrt.SolverError(f"dynamic plan: no static shape for the first command ({first.message})", first.status,
                               first.residual)
    plant = usrt.ElasticPlant(tail, stiffness=stiffness, damping=damping, toe_tension=toe_tension, rtol=1e-4,
                              atol=1e-6)
    plant.reset(-HOLD_CYCLES * period, first.q, None, u[0])
    plant.advance(t[0], [-HOLD_CYCLES * period, t[0]], np.stack([u[0], u[0]]))
    rate = np.gradient(u, t, axis=0)
    q, T, Tm = [plant.q], [plant.T], [plant.motor_tensions]
    for i in range(1, len(t)):
        plant.advance(t[i], t[i - 1:i + 1], u[i - 1:i + 1], rate[i - 1:i + 1])
        q.append(plant.q)
        T.append(plant.T)
        Tm.append(plant.motor_tensions)
    return np.array(q), np.array(T), np.array(Tm)


def plan_dynamic_feed_forward(feedback, t, u0, stiffness, damping=50.0, toe_tension=1.0, iterations=25, gain=0.3,
                              lead=5, smoothing=21):
    """The commands, from ``u0`` (N, 3, n_segments: the static plan's, slack margins and
    all) at the cycle times t, that carry the model's tip along ``feedback.q_plan``
    (``feedback``: a :class:`~usrt.control.shape_feedback.ShapeFeedback` over the same
    samples, whose cable step is used). ``lead``, ``smoothing``: samples.

    :raises InputError: for a rigid model (no stiffness) or samples that do not match."""
    if stiffness is None:
        raise InputError("the dynamic feed-forward needs the cables' stiffness ([control] cable_stiffness)")
    tail, readings = feedback.tail, feedback.estimator.readings
    t, u = np.asarray(t, float), np.array(u0, float)
    if len(t) < 2 or u.shape != (len(t), 3, tail.n_segments) or len(feedback.q_plan) != len(t):
        raise InputError(f"dynamic plan: {len(t)} times, commands of shape {u.shape} and {len(feedback.q_plan)} "
                         f"planned shapes do not match")
    tip_ref = np.array([feedback.tip(x) for x in feedback.q_plan])
    kernel = np.ones(smoothing) / smoothing
    rate = np.gradient(u, t, axis=0)  # the cables' commanded rates: with friction, their sliding
    plan = None
    history = []
    for it in range(iterations + 1):
        q, T, Tm = model_response(tail, t, u, stiffness, damping, toe_tension)
        tips = np.array([feedback.tip(x) for x in q])
        rms = float(np.sqrt(np.mean(np.sum((tips - tip_ref) ** 2, axis=1))))
        history.append(rms)
        candidate = DynamicPlan(t, u.copy(), T, q, history, it, Tm)
        if (plan is None or rms < plan.tip_rms[plan.best]) and within_limits(feedback.module, candidate):
            plan = candidate
        if it == iterations:
            break
        step = np.zeros_like(u)
        for s in range(len(t)):
            ahead = min(len(t) - 1, s + lead)
            taut = tuple(tuple(j + 1 for j in range(3) if T[ahead][j, k] > 0) for k in range(tail.n_segments))
            d = feedback.cable_step(q[ahead], T[ahead], feedback.q_plan[ahead], taut, rate[ahead])
            if d is not None:
                step[s] = readings.to_cables(d)
        half = smoothing // 2
        padded = np.pad(step, ((half, half), (0, 0), (0, 0)), mode="edge")
        step = np.apply_along_axis(lambda x: np.convolve(x, kernel, mode="valid"), 0, padded)
        u = limited_step(feedback.module, DynamicPlan(t, u, T, q, motor_tensions=Tm), gain * step, smoothing)
        rate = np.gradient(u, t, axis=0)
    if plan is None:
        raise InputError("dynamic plan: the static plan's commands are beyond a motor's limits already")
    plan.tip_rms = history
    return plan


def limited_step(module, plan, step, width, passes=40):
    """plan.u + step, the step eased out around each sample and motor where it would take
    a command beyond a motor's limit (halved there over a cosine bump of ``width`` samples
    either side, pass after pass) -- halving it everywhere for a limit at one sample would
    stall the learning on every other. Where it cannot be brought within the limits (a
    torque limit, or commands beyond them already), the learning goes on from commands
    beyond them: they are never kept, and may come back within."""
    scale = np.ones_like(step)
    index = {m.name: m for m in module.motors}
    n = np.arange(len(plan.t))
    for _ in range(passes):
        trial = plan.u + scale * step
        try:
            dynamic_setpoints(module, DynamicPlan(plan.t, trial, plan.T, plan.q, motor_tensions=plan.motor_tensions))
            return trial
        except SetpointLimitError as e:
            if e.sample is None or e.motor not in index:
                scale *= 0.5
                continue
            m = index[e.motor]
            bump = 0.5 * (1 + np.cos(np.pi * np.clip((n - e.sample) / width, -1, 1)))
            scale[:, m.cable - 1, m.segment - 1] *= 1 - 0.5 * bump
    return trial


def within_limits(module, plan):
    try:
        dynamic_setpoints(module, plan)
    except SetpointLimitError:
        return False
    return True


def dynamic_setpoints(module, plan, lines=None):
    """The setpoints of a dynamic plan: its commands as positions (the slack margins are in
    them already), their rates as velocities, its motor tensions as the torque feed-forward
    (zero on the cables the model has slack). Limits checked as for any setpoints."""
    everything = tuple((1, 2, 3) for _ in range(plan.u.shape[2]))
    return module.setpoints(plan.t, plan.u, plan.pulled(), [everything] * len(plan.t), lines=lines)
