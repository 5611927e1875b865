""":func:`run`: solve a trajectory with the kinematic, static or dynamic model into a
:class:`usrt.Solution` -- what ``usrt-run`` does before it writes anything.

Every check that can refuse a trajectory (its file, joint angles beyond the stops,
displacements beyond what any cable can move, options that do not apply to the model,
motor limits) raises :class:`usrt.InputError` before the first solve ends, or right
after it for the motor limits; a numerical failure is reported per sample in
``Solution.status`` and in the summary, never raised.
"""

import dataclasses
import math
import os
import secrets
import time

import numpy as np

from usrt import _core, springs as spring_design, task_targets, taut_sets
from usrt.base_file import read_base
from usrt.body_file import read_body
from usrt.tail import Tail
from usrt.errors import InputError, SimulationError
from usrt.parameter_file import load_parameters
from usrt.reachable import displacement_bounds, first_displacement_beyond, first_row_beyond_stops
from usrt.solution import MODELS, SOLVED, Solution, body_tilt
from usrt.trajectory_file import TrajectoryFile, read_trajectory

SPRING_CHOICES = ("zero", "vertical", "horizontal", "vertical-unconstrained", "horizontal-unconstrained", "paper")
DEFAULT_RTOL, DEFAULT_ATOL = 1e-6, 1e-8
# the solved shape further than this from the commanded joint angles draws a warning
ANGLE_ERROR_WARNING = 1e-3  # rad
_CHUNK = 250  # static samples a chunk: the progress bar's step


def _tolerance(name, value, default):
    if value is None:
        return default
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
        raise InputError(f"{name} {value!r}: must be a finite number > 0")
    return float(value)


def parameters(params=None, springs=None):
    """The run's Parameters: ``params`` (Parameters, a TOML file or None for the spec's),
    with the extension springs of ``springs`` (one of SPRING_CHOICES) if given."""
    if params is None:
        p = _core.Parameters()
    elif isinstance(params, _core.Parameters):
        p = params.copy()
    else:
        p = load_parameters(os.fspath(params))
    if springs is None:
        return p
    if springs not in SPRING_CHOICES:
        raise InputError(f"springs {springs!r}: expected one of {', '.join(SPRING_CHOICES)}")
    if springs == "paper":
        p.k_ex = _core.Parameters().k_ex
    else:
        method, _, free = springs.partition("-")
        p.k_ex = spring_design.design(p, method, constrained=not free).k
    return p


def actuation_module(module, n_segments):
    """``module``: an ActuationModule, a TOML file, or None for the default six motors."""
    from usrt.control import ActuationModule  # (the control layer loads python-can: only when run)

    if module is None:
        return ActuationModule().validate(n_segments)
    if isinstance(module, ActuationModule):
        return module.validate(n_segments)
    return ActuationModule.from_toml(os.fspath(module), n_segments)


def _check_reachable(tail, traj):
    p = tail.params
    if traj.kind in task_targets.UNITS:
        return  # inverse statics answers a target out of reach with the nearest reachable one, flagged
    if traj.kind == "q":
        over = first_row_beyond_stops(traj.q_des, p.beta_lim)
        if over is not None:
            s, joint, beta = over
            raise InputError(f"{traj.label}:{traj.lines[s]}: joint {joint} bends {np.degrees(beta):.3f} deg, beyond "
                             f"the stop at {np.degrees(p.beta_lim):.3f} deg")
        return
    bounds = displacement_bounds(tail)
    over = first_displacement_beyond(traj.delta_des, traj.prescribed, bounds)
    if over is not None:
        s, j, k, value, bound = over
        raise InputError(f"{traj.label}:{traj.lines[s]}: d{j}_{k} = {value:g} m is beyond the {bound:.4f} m cable "
                         f"{j} of segment {k} can move with every joint within its stops; cable displacements are "
                         f"in metres (were these millimetres?)")


def run(trajectory, model="static", params=None, springs=None, module=None, rtol=None, atol=None, progress=None,
        base=None, body=None, body_state=None):
    """Solve ``trajectory`` -- a trajectory file (``"-"``: standard input) or a
    :class:`usrt.trajectory_file.TrajectoryFile` -- with ``model`` (kinematic, static or
    dynamic). ``params``: Parameters, a parameter TOML file or None; ``springs``: one of
    SPRING_CHOICES, replacing k_ex; ``module``: an ActuationModule, a module TOML file or
    None (its setpoints: :meth:`Solution.setpoints`); ``rtol``, ``atol``: the dynamic
    model's tolerances; ``progress(phase, done, total)`` is called as the reading,
    solving ("solve") and writing go. ``base``: the base's motion, a base-motion file
    (:mod:`usrt.base_file`) or a :class:`usrt.BaseMotion` covering the trajectory's times;
    default the still, level base. The static model takes a still base only. ``body``:
    the floating body carrying the tail in flight instead (dynamic model only), a body
    file (:mod:`usrt.body_file`, its ``[initial]`` state with it) or a :class:`usrt.Body`
    with ``body_state`` (a :class:`usrt.BodyState`; default at rest, level).

    :raises InputError: a malformed file or option, a trajectory out of reach.
    """
    started = time.perf_counter()
    if model not in MODELS:
        raise InputError(f"model {model!r}: expected one of {', '.join(MODELS)}")
    if model != "dynamic":
        given = [name for name, v in (("rtol", rtol), ("atol", atol)) if v is not None]
        if given:
            raise InputError(f"{' and '.join(given)}: tolerances of the dynamic model; the {model} model has none")
    rtol = _tolerance("rtol", rtol, DEFAULT_RTOL)
    atol = _tolerance("atol", atol, DEFAULT_ATOL)
    p = parameters(params, springs)
    tail = Tail(p)
    module_path = module_file(module)
    module = actuation_module(module, p.n_segments)
    report = progress or (lambda phase, done, total: None)
    if isinstance(trajectory, TrajectoryFile):
        traj = trajectory
    else:
        traj = read_trajectory(trajectory, p.n_links, p.n_segments,
                               progress=lambda done, total: report("read", done, total), tie_off=p.tie_off)
    if model == "kinematic" and traj.kind != "q":
        raise InputError("the kinematic model needs joint-angle columns (phi1.., theta1..)")
    if model == "dynamic" and traj.kind == "delta" and not traj.prescribed.all():
        raise InputError(f"{traj.label}: the dynamic model needs joint angles or all six cable columns")
    _check_reachable(tail, traj)
    motion, base_file = _base_motion(base, traj, model)
    floating, start, body_path = _floating_body(body, body_state, model, base)
    if motion is not None and traj.kind in task_targets.UNITS and not motion.is_still:
        where = "base" if base_file is None else "<stdin>" if base_file == "-" else os.path.basename(base_file)
        raise InputError(f"{where}: the base moves, and a task-space target is solved by inverse statics, which "
                         "takes a still base (its tilt alone); give joint angles or cable displacements on a moving base")

    solve = {"kinematic": _kinematic, "static": _static, "dynamic": _dynamic}[model]
    solved = traj
    if traj.kind in task_targets.UNITS:
        # inverse statics along the path; the dynamic model then follows its motors' setpoints (slack cables paid out)
        plan, plan_stats = task_targets.solve(tail, traj, motion)
        report("solve", len(traj.t) if model == "static" else 0, len(traj.t))
        if model == "static":
            solve = lambda *args: (plan, plan_stats)
        else:
            failed = np.nonzero(~np.isin(plan["status"], SOLVED))[0]
            if failed.size:
                s = failed[0]
                raise InputError(f"{traj.label}:{traj.lines[s]}: the task target did not solve "
                                 f"({plan['status'][s]}); the dynamic model follows the solved cable displacements "
                                 f"and needs all of them")
            solved = dataclasses.replace(traj, kind="delta", delta_des=task_targets.dynamic_commands(plan, traj.t, module),
                                         prescribed=np.ones((3, p.n_segments), dtype=bool))
    arrays, stats = solve(tail, solved, rtol, atol, lambda done: report("solve", done, len(traj.t)), motion,
                          **({} if floating is None else {"body": floating, "body_state": start}))
    solution = Solution(model, traj.t, params=p, module=module, lines=traj.lines, source=traj.path,
                        q_des=traj.q_des, delta_des=solved.delta_des, **arrays)
    _derived(tail, solution)
    if traj.kind in task_targets.UNITS:
        solution.task_error = task_targets.errors(tail, traj, solution.q)
        solution.task_unit = task_targets.UNITS[traj.kind]
    solution.summary = _summary(solution, traj, stats, p, springs, module, module_path,
                                time.perf_counter() - started)
    if traj.kind in task_targets.UNITS:
        solution.summary["task"] = task_targets.summary(solution, traj, plan["status"])
    if traj.warnings:
        solution.summary["input_warnings"] = list(traj.warnings)
    if base is not None:
        solution.summary["base"] = {"file": base_file, "still": bool(motion.is_still)}
    if floating is not None:
        solution.summary["body"] = _body_summary(solution, floating, start, body_path)
    return solution


def _floating_body(body, state, model, base):
    """(Body or None, BodyState or None, its file's absolute path or None), checked against
    the model and the base."""
    if body is None:
        if state is not None:
            raise InputError("body_state: the state of a floating body, and no body is given")
        return None, None, None
    if model != "dynamic":
        raise InputError(f"body: a floating body moves under the tail's loads, which the {model} model does not "
                         "compute; solve it with the dynamic model")
    if base is not None:
        raise InputError("body: the tail is on a prescribed base or on a floating body, not both (give base or body)")
    if isinstance(body, _core.Body):
        if state is not None and not isinstance(state, _core.BodyState):
            raise InputError(f"body_state: expected a usrt.BodyState, got {type(state).__name__}")
        return body, state or _core.BodyState(), None
    if state is not None:
        raise InputError("body_state: a body file holds its own [initial] state; give body_state with a usrt.Body")
    path = os.path.abspath(os.fspath(body))
    floating, start = read_body(path)
    return floating, start, path


def _body_summary(solution, body, start, path):
    """The floating body and what it did: its pose at the start and the end (roll, pitch,
    yaw and tilt), the peak angular speed."""
    pose = solution.body
    out = {"file": path, "mass_kg": body.mass, "inertia_kgm2": body.inertia.tolist(), "com_m": body.com.tolist(),
           "initial": {"position_m": start.position.tolist(), "orientation": start.orientation.tolist(),
                       "velocity_m_s": start.velocity.tolist(),
                       "angular_velocity_rad_s": start.angular_velocity.tolist()}}
    solved = np.nonzero(np.isfinite(pose["orientation"]).all(axis=1))[0]
    ends = {}
    for name, s in (("start", solved[0] if solved.size else None), ("end", solved[-1] if solved.size else None)):
        if s is None:
            ends[name] = None
            continue
        rpy = _core.BasePose(orientation=pose["orientation"][s]).rpy
        ends[name] = {"t": float(solution.t[s]), "rpy_rad": rpy.tolist(),
                      "tilt_rad": float(body_tilt(pose["orientation"][s])), "position_m": pose["position"][s].tolist()}
    out.update(ends)
    speed = np.linalg.norm(pose["angular_velocity"], axis=1)
    s = int(np.nanargmax(speed)) if solved.size else None
    out["peak_angular_speed_rad_s"] = None if s is None else float(speed[s])
    out["peak_angular_speed_t"] = None if s is None else float(solution.t[s])
    return out


def _base_motion(base, traj, model):
    """(BaseMotion or None, its file's absolute path or None), checked against the
    trajectory's times and the model."""
    if base is None:
        return None, None
    path = None
    if isinstance(base, _core.BaseMotion):
        motion, label, last = base, "base", None
    elif os.fspath(base) == "-" and traj.path == "-":
        raise InputError("base: standard input already holds the trajectory; give the base motion as a file")
    else:
        path = "-" if os.fspath(base) == "-" else os.path.abspath(os.fspath(base))
        motion, lines = read_base(base)
        label, last = ("<stdin>" if path == "-" else os.path.basename(path)), lines[-1]
    if motion.t_begin > traj.t[0] or motion.t_end < traj.t[-1]:
        where = f"{label}:{last}" if last is not None else label
        raise InputError(f"{where}: the base motion covers {motion.t_begin:g} to {motion.t_end:g} s, shorter than "
                         f"the trajectory {traj.label} ({traj.t[0]:g} to {traj.t[-1]:g} s)")
    if model == "static" and not motion.is_still:
        raise InputError(f"{label}: the base moves (it turns or accelerates), and the static model takes a still "
                         "base (its tilt alone); solve a moving base with --model kinematic or dynamic")
    return motion, path


def new_run_id():
    """When (UTC) and a random tag: what ties the files of one run together."""
    return time.strftime("%Y%m%dT%H%M%SZ", time.gmtime()) + "-" + secrets.token_hex(3)


def module_file(module):
    return os.path.abspath(os.fspath(module)) if isinstance(module, (str, os.PathLike)) else None


def _cable_displacements(tail, q):
    """(steps, 3, n_segments) of q (steps, nq); NaN rows stay NaN."""
    out = np.full((len(q), 3, tail.n_segments), np.nan)
    for s in np.nonzero(np.isfinite(q).all(axis=1))[0]:
        out[s] = tail.cable_displacements(q[s])
    return out


def _trajectory(traj):
    """The engine's C2 interpolant of the trajectory's samples."""
    return _core.Trajectory(traj.t, q_des=traj.q_des) if traj.kind == "q" else \
        _core.Trajectory(traj.t, delta_des=traj.delta_des)


def _commanded_rates(tail, traj):
    """(steps, 3, n_segments) commanded cable rates, m/s, for the cables' friction
    (docs/model.md section 10); None without friction (the static model does not need them)."""
    if tail.params.mu_cable == 0:
        return None
    if len(traj.t) < 2:
        return np.zeros((len(traj.t), 3, tail.n_segments))
    return _trajectory(traj).cable_rates(tail, traj.t)


def _kinematic(tail, traj, rtol, atol, progress, base):
    steps = len(traj.t)
    delta = _cable_displacements(tail, traj.q_des)
    # the prescribed motion: q_des with the C2 interpolant's rates, as the dynamic model reads it
    if steps > 1:
        q, v, vdot = _core.Trajectory(traj.t, q_des=traj.q_des).evaluate(traj.t)
    else:
        q, v, vdot = traj.q_des, np.zeros_like(traj.q_des), np.zeros_like(traj.q_des)
    wrench = tail.body_wrench(q, v, vdot, base=base, t=None if base is None else traj.t)
    progress(steps)
    # no tensions, so no taut sets: the setpoints pay every cable out by the slack margin
    none = np.full((steps, 3, tail.n_segments), np.nan)
    return dict(q=traj.q_des.copy(), T=none, motor_tensions=none.copy(), delta=delta, taut=None,
                status=np.full(steps, "kinematic", dtype=object), body_wrench=wrench), {}


def _static(tail, traj, rtol, atol, progress, base):
    delta_des = traj.delta_des if traj.kind == "delta" else _cable_displacements(tail, traj.q_des)
    steps = len(traj.t)
    fixed = traj.taut()
    rates = _commanded_rates(tail, traj)
    Tm = np.full((steps, 3, tail.n_segments), np.nan)
    if fixed is None:
        # in chunks, each continuing from the last converged step, for the progress bar
        q = np.full((steps, tail.nq), np.nan)
        T = np.full((steps, 3, tail.n_segments), np.nan)
        taut = np.zeros((steps, tail.n_segments, taut_sets.CABLES), dtype=bool)
        status = np.empty(steps, dtype=object)
        iterations = np.zeros(steps, int)
        wrench = np.full((steps, 6), np.nan)
        warm = {}
        for start in range(0, steps, _CHUNK):
            part = slice(start, min(start + _CHUNK, steps))
            sol = tail.static_trajectory(delta_des[part], base=base,
                                         delta_rate_seq=None if rates is None else rates[part], **warm)
            q[part], T[part], Tm[part] = sol.q, sol.T, sol.motor_tensions
            taut[part] = sol.taut_mask
            status[part], iterations[part], wrench[part] = sol.status, sol.iterations, sol.body_wrench
            ok = np.nonzero(sol.converged)[0]
            if ok.size:
                s = ok[-1]
                warm = {"q0": sol.q[s], "T0": sol.T[s], "taut": sol.taut[s]}
            progress(part.stop)
    else:
        # two cables per segment prescribed: those are tensioned throughout
        q = np.full((steps, tail.nq), np.nan)
        T = np.full((steps, 3, tail.n_segments), np.nan)
        taut = np.zeros((steps, tail.n_segments, taut_sets.CABLES), dtype=bool)
        status, iterations = np.empty(steps, dtype=object), np.zeros(steps, int)
        wrench = np.full((steps, 6), np.nan)
        q0 = T0 = None
        for s in range(steps):
            r = tail.solve_static(delta_des[s], q0=q0, T0=T0, taut=fixed, base=base,
                                  delta_rate=None if rates is None else rates[s])
            iterations[s] = r.iterations
            status[s] = "negative_tension" if r.converged and not r.physical else r.status
            if r.converged:
                q[s], T[s], Tm[s], wrench[s] = r.q, r.T, r.motor_tensions, r.body_wrench
                taut[s] = taut_sets.from_engine([r.taut], tail.n_segments)[0]
                q0, T0 = r.q, r.T
            if s % _CHUNK == _CHUNK - 1 or s == steps - 1:
                progress(s + 1)
    ok = np.isin(status, SOLVED)
    q[~ok], T[~ok], Tm[~ok], wrench[~ok] = np.nan, np.nan, np.nan, np.nan  # an unconverged sample has no shape
    delta = _cable_displacements(tail, q)
    stats = {"newton_iterations_total": int(np.sum(iterations)), "newton_iterations_max": int(np.max(iterations))}
    return dict(q=q, T=T, motor_tensions=Tm, delta=delta, taut=taut, status=status, body_wrench=wrench), stats


def _dynamic(tail, traj, rtol, atol, progress, base, body=None, body_state=None):
    trajectory = _trajectory(traj)
    options = _core.SimulationOptions(rtol=rtol, atol=atol)
    steps = len(traj.t)
    failure = None
    try:
        res = tail.simulate(trajectory, traj.t, options=options, progress=lambda done, total: progress(done), base=base,
                            body=body, body_state=body_state)
    except SimulationError as e:
        res, failure = e.partial, e
    del trajectory  # (its spline is as large as the samples)
    n = 0 if res is None else len(res)
    # the engine's arrays themselves (no copy: a long run's result is held once), padded
    # past the time a failed run reached with NaN, and with no taut cable
    cables = (3, tail.n_segments)
    shapes = {"q": (tail.nq,), "v": (tail.nq,), "T": cables, "motor_tensions": cables, "delta": cables,
              "body_wrench": (6,)}
    arrays = {name: _padded(getattr(res, name) if n else None, steps, shape, np.nan) for name, shape in shapes.items()}
    arrays["taut"] = _padded(res.taut_mask if n else None, steps, (tail.n_segments, taut_sets.CABLES), False)
    arrays["status"] = np.array(["dynamic"] * n + ["not_reached"] * (steps - n), dtype=object)
    stats = dict(res.stats) if n else {}
    stats["switch_events"] = [{"t": e["t"], "segment": e["segment"], "from": taut_sets.set_text(e["from"]),
                               "to": taut_sets.set_text(e["to"])} for e in (res.events if n else [])]
    if failure is not None:
        stats["failure"] = {"t": failure.t, "flag": failure.flag, "message": str(failure)}
    if body is not None:
        # the floating body's pose and twist (BodyState's conventions); NaN where not reached
        arrays["body"] = {key: _padded(getattr(res, "body_" + key) if n else None, steps, (width,), np.nan)
                          for key, width in (("position", 3), ("orientation", 4), ("velocity", 3),
                                             ("angular_velocity", 3))}
    return arrays, stats


def _padded(a, steps, shape, blank):
    """``a`` (its first rows, or None for none) as ``steps`` rows of ``shape``: ``a`` itself
    when it has them all, else a copy with ``blank`` (NaN, or False) past its end."""
    if a is not None and len(a) == steps:
        return a
    out = np.full((steps,) + shape, blank, dtype=type(blank))
    if a is not None:
        out[:len(a)] = a
    return out


def _derived(tail, solution):
    """Tip positions, and the angle error against commanded joint angles."""
    ok = np.nonzero(np.isfinite(solution.q).all(axis=1))[0]
    for s in ok:
        solution.tip[s] = tail.kinematics(solution.q[s])["disks"][-1]
    if solution.q_des is not None and solution.model != "kinematic":
        with np.errstate(invalid="ignore"):
            solution.angle_error = np.abs(solution.q - solution.q_des).max(axis=1)


def _wrench_peaks(solution):
    """The largest |F_b| (N) and |M_b| (N m) over the samples, with their times (None where no
    sample solved)."""
    out = {}
    for key, unit, part in (("force", "N", slice(0, 3)), ("moment", "Nm", slice(3, 6))):
        size = np.linalg.norm(solution.body_wrench[:, part], axis=1)
        finite = np.isfinite(size)
        s = int(np.argmax(np.where(finite, size, -1.0))) if finite.any() else None
        out[f"peak_{key}_{unit}"] = None if s is None else float(size[s])
        out[f"peak_{key}_t"] = None if s is None else float(solution.t[s])
    return out


def _summary(solution, traj, stats, params, springs, module, module_path, runtime):
    from usrt import __version__

    S = params.n_segments
    failed = solution.failed
    switches = stats.pop("switch_events", None)
    if switches is None:
        switches = solution.pair_switches()
    def peaks(T, name):
        with np.errstate(all="ignore"):
            return {f"{name}{j + 1}_{k + 1}": (float(np.nanmax(T[:, j, k])) if np.isfinite(T[:, j, k]).any() else None)
                    for k in range(S) for j in range(3)}

    peak = peaks(solution.T, "T")
    summary = {
        "run_id": new_run_id(),
        "usrt_version": __version__,
        "trajectory": "-" if traj.path == "-" else os.path.abspath(traj.path),
        "name": traj.name,
        "model": solution.model,
        "samples": len(solution),
        "failed_samples": int(len(failed)),
        "first_failed_line": int(traj.lines[failed[0]]) if len(failed) else None,
        "solver": stats,
        "peak_tension_N": peak,
        "peak_motor_tension_N": peaks(solution.motor_tensions, "Tm"),
        "pair_switches": switches,
        "runtime_s": runtime,
        "springs": springs,
        "parameters": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in params.to_dict().items()},
        "module": {"file": module_path, "motors": [m.name for m in module.motors],
                   "slack_margin_m": module.slack_margin, "slack_ramp_s": module.slack_ramp,
                   "rate_hz": module.can.rate_hz, "bitrate": module.can.bitrate},
    }
    summary["body_wrench"] = _wrench_peaks(solution)
    if np.isfinite(solution.angle_error).any():
        s = int(np.nanargmax(solution.angle_error))
        summary["angle_error_rad"] = {"max": float(solution.angle_error[s]), "line": int(traj.lines[s]),
                                      "t": float(solution.t[s]),
                                      "rms": float(np.sqrt(np.nanmean(np.square(solution.angle_error))))}
    return summary
