"""Body-moment tracking: a moment the tail is to exert on the body that carries it (a
yaw-turn or a roll-rejection moment for a legged robot; ``M_b`` about o_1 in base axes,
weight and inertia, docs/model.md section 8), turned into cable commands by the dynamic
model, and the moment a run through the plant achieved against it.

A target file names the components it sets (:func:`read_body_moment`); the others are left
to the plan. :func:`body_moment_setpoints` plans the motion on the DAE
(:func:`usrt.control.moment_plan.plan_moment`: its residual and the limits it reaches are
the plan's figures, never hidden; after the target's last sample it brings the tail to rest
over a settle window, so that the stream ends where the drives hold it), turns it into
commands for the tail on elastic cables (each reeled in by its stretch) and runs that
model under them for the dynamic feed-forward (velocity offsets, torque); the motors'
limits are the setpoints' check (a plan beyond them is refused). :func:`tracking_error` is
the figure of a run: the moment achieved against the target, in the components named,
over the target's span (the settle window is not in it).

Times: the plan, the setpoints and a closed loop's ``t`` are on the target's axis. A
stream's own clock -- the module time, as in a drive fault's ``t`` -- starts at the first
cycle after the SDO bring-up: the enable sequence, then the approach (a cosine move from
where the drives power up to the first setpoint at ``[can] approach_speed`` of the speed
limit: about 2 s to the default rest bend), and only then the stream, whose first
setpoint is the target's first sample (:attr:`ClosedLoopMoment.stream_start_s`).
"""

from dataclasses import dataclass, field

import numpy as np

from usrt.control.cable_readings import CableElasticity, CableReadings
from usrt.control.dynamic_plan import DynamicPlan, dynamic_setpoints, model_response
from usrt.control.moment_plan import motor_limits_reached, plan_moment, rms_norm
from usrt.csv_table import column_numbers, read_checked
from usrt.errors import ControlError, InputError
from usrt.solution import WRENCH_COLUMNS

#: the target file's columns beside ``t``: the moment, N m, as solution.csv has it
MOMENT_COLUMNS = WRENCH_COLUMNS[3:]
#: the same, short
SHORT_COLUMNS = ("Mx", "My", "Mz")


def read_body_moment(path):
    """``(t, moment (N, 3), components)`` of a target file: ``t`` (s, increasing) and any of
    ``Mx, My, Mz`` (N m; or ``Mb_x, Mb_y, Mb_z``, as a solution.csv has them, which is a
    target file too), an optional ``# units:`` row; ``components``: the indices of the
    columns given (the others are NaN in ``moment``: free for the plan).

    :raises InputError: naming the file, the column and the row of what is wrong (a
        column given twice; a target of zero in every component it names)."""
    _, units, header, cells = read_checked(path, ("t",))
    repeated = [name for i, name in enumerate(header) if name in header[:i]]
    if repeated:
        raise InputError(f"{path}: column {repeated[0]} appears twice")
    names = {}
    for k, (short, long) in enumerate(zip(SHORT_COLUMNS, MOMENT_COLUMNS)):
        given = [name for name in (short, long) if name in cells]
        if len(given) == 2:
            raise InputError(f"{path}: both {short} and {long}: give each component once")
        if given:
            names[k] = given[0]
    if not names:
        raise InputError(f"{path}: no moment column: expected any of {', '.join(SHORT_COLUMNS)} "
                         f"(or {', '.join(MOMENT_COLUMNS)})")
    unknown = [name for name in header if name != "t" and name not in names.values()]
    if unknown:
        raise InputError(f"{path}: column {unknown[0]}: not t, {', '.join(SHORT_COLUMNS)} or {', '.join(MOMENT_COLUMNS)}")
    if units is not None:
        if len(units) != len(header):
            raise InputError(f"{path}: units row: {len(units)} units for {len(header)} columns")
        expected = {"t": "s", **{name: "N m" for name in names.values()}}
        for name, unit in zip(header, units):
            if unit.replace("*", " ").replace("·", " ") != expected[name]:
                raise InputError(f"{path}: units row: column {name} in {unit!r}, expected {expected[name]!r}")
    t = column_numbers(path, "t", cells["t"])
    moment = np.full((len(t), 3), np.nan)
    for k, name in names.items():
        moment[:, k] = column_numbers(path, name, cells[name])
    components = tuple(sorted(names))
    for name, values in [("t", t)] + [(names[k], moment[:, k]) for k in components]:
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise InputError(f"{path}: row {bad[0] + 1}: {name} is empty or not finite")
    if len(t) < 4:
        raise InputError(f"{path}: {len(t)} rows; a body-moment target needs at least 4")
    steps = np.flatnonzero(np.diff(t) <= 0)
    if steps.size:
        raise InputError(f"{path}: row {steps[0] + 2}: t = {t[steps[0] + 1]:g} does not increase")
    if not np.any(moment[:, list(components)]):
        raise InputError(f"{path}: {', '.join(names[k] for k in components)}: zero in every row: no moment to track")
    return t, moment, components


def _derivatives(t, x):
    return np.gradient(x, t, axis=0)


def body_moment(tail, t, q, v=None):
    """(N, 3), N m: the body moment of the motion q (N, nq) at the times t, its velocity v
    (default q's gradient) and its acceleration v's gradient."""
    v = _derivatives(t, q) if v is None else v
    return tail.body_wrench(q, v, _derivatives(t, v))[:, 3:]


def tracking_error(target_t, target, t, moment, components=(0, 1, 2)):
    """The achieved ``moment`` (M, 3) at times ``t`` against the target (N, 3) at
    ``target_t``, in its ``components``, over the target's span: (RMS error norm N m, over
    the target's RMS norm), the target interpolated to the achieved samples.

    :raises InputError: for no sample of ``t`` in the target's span, or a target of zero there."""
    components = list(components)
    inside = (t >= target_t[0] - 1e-9) & (t <= target_t[-1] + 1e-9)
    if not inside.any():
        raise InputError(f"t: no sample in the target's span {target_t[0]:g}..{target_t[-1]:g} s")
    wanted = np.stack([np.interp(t[inside], target_t, target[:, i]) for i in components], axis=1)
    scale = rms_norm(wanted)
    if scale == 0:
        raise InputError("target: zero in every named component over the span: the relative error has no scale")
    error = rms_norm(moment[inside][:, components] - wanted)
    return error, error / scale


@dataclass
class BodyMomentTracking:
    """What :func:`body_moment_setpoints` makes: ``setpoints`` to stream (the elastic
    model's commands, their rates as velocity offsets and its motor tensions as the torque
    feed-forward; None when those commands reach a motor's limit: ``binding`` names it),
    the dynamic ``plan`` they come from (a
    :class:`~usrt.control.moment_plan.MomentPlan` at the cycle times), the ``model`` (a
    :class:`~usrt.control.dynamic_plan.DynamicPlan`: the tail on elastic cables under the
    commands) and ``model_moment`` (N, 3), its body moment -- ``model_error``, its relative
    RMS error against the target: what the plan leaves to the cables' stretch, before any
    drive; ``binding``: the motors' limits the elastic commands reach (a
    :class:`~usrt.control.moment_plan.Binding` each, ``source`` "elastic commands"), beside
    the plan's own ``plan.binding``."""

    setpoints: object
    plan: object
    model: DynamicPlan
    model_moment: np.ndarray
    model_error: float
    binding: list = field(default_factory=list)

    @property
    def limits_reached(self):
        """Every limit reached: the plan's, then the elastic commands'."""
        return list(self.plan.binding) + list(self.binding)


def body_moment_setpoints(tail, module, t, target, stiffness, damping=50.0, toe_tension=1.0, components=(0, 1, 2),
                          **plan_options):
    """The setpoints that make the tail exert ``target`` (N, 3), N m, in its
    ``components``, at times ``t`` on the body: the commanded bends planned on the dynamic
    model at the module's cycle rate (:func:`~usrt.control.moment_plan.plan_moment`,
    ``plan_options`` its), then :func:`elastic_setpoints` (no setpoints where the elastic
    commands reach a motor's limit: the tracking's ``binding`` names it)."""
    cycles, wanted = cycle_samples(module, t, target)
    plan = plan_moment(tail, cycles, wanted, components, module=module, **plan_options)
    return elastic_setpoints(tail, module, plan, stiffness, damping, toe_tension)


def cycle_samples(module, t, target):
    """The module's cycle times over ``t`` and the target (N, 3) interpolated to them."""
    period = 1.0 / module.can.rate_hz
    t = np.asarray(t, float)
    cycles = t[0] + period * np.arange(int(np.floor((t[-1] - t[0]) / period + 1e-9)) + 1)
    target = np.asarray(target, float)
    return cycles, np.stack([np.interp(cycles, t, target[:, i]) for i in range(3)], axis=1)


def slack_margined(module, plan):
    """(N, 3, n_segments) m: a plan's cables with the module's slack margins added where its
    dynamic solution has them slack, as :meth:`ActuationModule.setpoints` adds them (but
    with no limit checked: the commands built on them are)."""
    delta = np.array(plan.delta, float)
    for m in module.motors:
        k, j = m.segment - 1, m.cable - 1
        pulled = np.array([sets is not None and m.cable in sets[k] for sets in plan.taut], dtype=bool)
        delta[:, j, k] += module.slack_margins(plan.t, pulled)
    return delta


def elastic_setpoints(tail, module, plan, stiffness, damping=50.0, toe_tension=1.0):
    """The setpoints of a :class:`~usrt.control.moment_plan.MomentPlan` at the cycle
    times: its cables with the module's slack margins on the cables the dynamic solution
    has slack (to the count, as the drives take them), each reeled in by its stretch under
    the solution's tension (the cables' elongation at ``stiffness``: the tail on elastic
    cables takes the DAE's shape), and the tail on those cables
    (:func:`~usrt.control.dynamic_plan.model_response`) run under them for the motors'
    tensions and the moment it makes.

    The motors' limits are checked on these commands, the ones streamed: the slack margins
    and the stretch add to the plan's cables, so they can reach a limit the plan's do not.
    Those they reach are the tracking's ``binding``, and then it has no ``setpoints``."""
    readings = CableReadings(module, tail.n_segments)
    counts = np.rint([readings.counts(d) for d in slack_margined(module, plan)])
    u = np.array([readings.paid_out(c) for c in counts]) - CableElasticity(stiffness, toe_tension).elongation(plan.T)
    t = np.asarray(plan.t, float)
    q, T, pulled = model_response(tail, t, u, stiffness, damping, toe_tension)
    model = DynamicPlan(t, u, T, q, motor_tensions=pulled)
    moment = body_moment(tail, t, q)
    error = plan_tracking_error(plan, t, moment)[1]
    binding = motor_limits_reached(module, t, model.u, model.pulled(), source="elastic commands")
    setpoints = None if binding else dynamic_setpoints(module, model)
    return BodyMomentTracking(setpoints, plan, model, moment, error, binding)


def plan_tracking_error(plan, t, moment):
    """:func:`tracking_error` of ``moment`` (M, 3) at ``t`` against a plan's target, over
    the target's span."""
    inside = plan.in_target
    return tracking_error(plan.t[inside], plan.target[inside], t, moment, plan.components)


@dataclass
class ClosedLoopMoment:
    """A stream through the simulated drives and the plant, a sample a cycle from the first
    (the approach's, the settle window's and the drives' settling after the stream
    included): ``t`` (M,), s on the target's axis; ``q``, ``v`` (M, nq): the plant's true
    state; ``moment`` (M, 3), N m, from it; ``rms_error`` (N m) and ``relative_error``
    against the target in its components, over the target's span; ``fault``: what stopped
    the run, None; ``stream_start_s``: the module time (the stream's clock, ``fault.t``'s)
    at which the first setpoint took effect, where ``t`` is ``target_start``, the target's
    first sample (None: the stream was not reached)."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    moment: np.ndarray
    rms_error: float
    relative_error: float
    fault: object
    stream_start_s: object = None
    target_start: float = 0.0

    @property
    def fault_t(self):
        """s on the target's axis: when the fault was detected (None: no fault, or none
        with a time, or the stream not reached)."""
        t = getattr(self.fault, "t", None)
        if t is None or self.stream_start_s is None:
            return None
        return t - self.stream_start_s + self.target_start

    def fault_text(self):
        """The fault, its time also on the target's axis (None: no fault)."""
        if self.fault is None:
            return None
        when = self.fault_t
        if when is None:
            return str(self.fault)
        return (f"{self.fault}: t = {when:.3f} s on the target's axis (module time counts from the bring-up; "
                f"the stream started at {self.stream_start_s:.3f} s)")


def closed_loop(tail, module, tracking, stiffness, damping=50.0, channel="usrt-body-moment", feedback=None,
                plant_path=None, log_path=None):
    """Stream ``tracking``'s setpoints (a :class:`BodyMomentTracking`) lockstep through
    firmware_sim's drives and the tail on elastic cables behind them (the virtual bus
    ``channel``), with ``feedback`` (a ShapeFeedback, None: the feed-forward alone); the
    body moment the plant exerts, against the plan's target.

    A run that stopped on a fault before the stream has no time base on the target's axis:
    its ``t`` and errors are NaN.

    :raises InputError: for a tracking without setpoints (its commands reach a motor's
        limit, named);
    :raises ControlError: when the stream was not reached and no fault says why."""
    from usrt.control.streaming import StreamRun  # (python-can: only when streamed)

    if tracking.setpoints is None:
        raise InputError("no setpoints to stream: the elastic-cable commands reach a motor's limit ("
                         + "; ".join(str(b) for b in tracking.binding) + ")")

    run = StreamRun(module, tracking.setpoints, {"interface": "virtual", "channel": channel}, sim=True,
                    feedback=feedback, plant=dict(tail=tail, stiffness=stiffness, damping=damping))
    try:
        report = run.run(log_path=log_path, plant_path=plant_path)
        pt, pq, pv = np.array(run.plant.t), np.array(run.plant.q), np.array(run.plant.v)
        reached = run.stream_reached()
    finally:
        run.close()
    plan = tracking.plan
    if reached is None and report.fault is None:
        raise ControlError(f"the stream was not reached ({len(pt)} plant samples) and no fault was reported")
    moment = tail.body_wrench(pq, pv, np.gradient(pv, pt, axis=0))[:, 3:]
    if reached is None:
        t = np.full(len(pt), np.nan)
        error = relative = float("nan")
    else:
        t = pt - reached + plan.t[0]
        if report.fault is not None and not ((t >= plan.t[0] - 1e-9) & (t <= plan.target_end + 1e-9)).any():
            error = relative = float("nan")  # the fault stopped it before the target's span
        else:
            error, relative = plan_tracking_error(plan, t, moment)
    return ClosedLoopMoment(t, pq, pv, moment, error, relative, report.fault, reached, float(plan.t[0]))
