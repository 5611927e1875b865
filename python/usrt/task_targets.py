"""Task-space trajectories in :func:`usrt.run` (docs/model.md section 9): a file's tip or
direction targets solved by inverse statics along the path (:meth:`usrt.Tail.task_trajectory`),
the task error of what was achieved, and the spans where the target was out of reach."""

import numpy as np

from usrt import taut_sets

UNITS = {"tip": "m", "directions": "rad"}


def targets(traj):
    """The keyword :meth:`usrt.Tail.task_trajectory` takes for the file's targets."""
    return {"tips": traj.tip_des} if traj.kind == "tip" else {"directions": traj.directions_des}


def solve(tail, traj, base=None):
    """The static answers along the file's targets on ``base`` (a still BaseMotion, None:
    the level base): the arrays of a static Solution, and the solver statistics. A step out
    of reach has the nearest reachable shape (status ``unreachable``); a step that failed is
    NaN with the solver's status."""
    sol = tail.task_trajectory(**targets(traj), base=base)
    status = np.array(sol.status, dtype=object)
    ok = np.asarray(sol.converged)
    q, T = np.array(sol.q), np.array(sol.T)
    q[~ok], T[~ok] = np.nan, np.nan
    wrench = np.full((len(q), 6), np.nan)
    if ok.any():
        # the static wrench: the tail's weight and its moment on the base
        wrench[ok] = tail.body_wrench(q[ok]) if base is None else tail.body_wrench(q[ok], base=base, t=traj.t[ok])
    iterations = np.asarray(sol.iterations)
    stats = {"newton_iterations_total": int(iterations.sum()), "newton_iterations_max": int(iterations.max()),
             "task_failed_steps": int(sol.failed_steps), "task_unreachable_steps": int(sol.unreachable_steps)}
    return dict(q=q, T=T, delta=np.array(sol.delta), taut=taut_sets.from_engine(sol.pairs, tail.n_segments),
                status=status, body_wrench=wrench), stats


def dynamic_commands(plan, t, module):
    """(steps, 3, n_segments) the cable displacements the dynamic model follows from a static
    plan: its motors' setpoints. A taut cable is commanded its solved displacement; a slack
    one (a pair's follower, the idle cables of a segment on one cable) is paid out beyond it
    by the module's slack margin, eased in and out over its slack ramp where a cable changes
    between taut and slack, as the setpoints pay it out. Commanded exactly to its solved
    displacement, a slack cable would start the DAE on its tension-zero boundary, where the
    taut set is undecided between hanging on one cable and a pair at zero tension."""
    delta = np.array(plan["delta"], float)
    taut = plan["taut"]
    for k in range(delta.shape[2]):
        for j in range(delta.shape[1]):
            delta[:, j, k] += module.slack_margins(t, taut[:, k, j])  # the setpoints' margin, the same function
    return delta


def errors(tail, traj, q):
    """(steps,) the achieved task quantity's distance from the target: |tip - target| (m),
    or the root sum over the segments of the squared angle between z_k and its target
    (rad); NaN where q is."""
    out = np.full(len(q), np.nan)
    ends = list(tail.params.tie_off)
    for s in np.nonzero(np.isfinite(q).all(axis=1))[0]:
        k = tail.kinematics(q[s])
        if traj.kind == "tip":
            out[s] = np.linalg.norm(k["disks"][-1] - traj.tip_des[s])
        else:
            z = np.array([k["rotations"][d][:, 2] for d in ends])
            t = traj.directions_des[s]
            # the angle as atan2(|z x t|, z . t): exact near 0, where arccos loses half the digits
            angle = np.arctan2(np.linalg.norm(np.cross(z, t), axis=1), np.sum(z * t, axis=1))
            out[s] = np.sqrt(np.sum(angle ** 2))
    return out


def unreachable_spans(solution, lines, status):
    """The runs of consecutive samples whose target was out of reach: first and last line
    and time, the sample count, and the largest task error over the span."""
    out = np.asarray([s == "unreachable" for s in status])
    spans, s, n = [], 0, len(out)
    while s < n:
        if not out[s]:
            s += 1
            continue
        e = s
        while e + 1 < n and out[e + 1]:
            e += 1
        err = solution.task_error[s:e + 1]
        spans.append({"first_line": int(lines[s]), "last_line": int(lines[e]), "t_begin": float(solution.t[s]),
                      "t_end": float(solution.t[e]), "samples": int(e - s + 1),
                      "max_task_error": float(np.nanmax(err)) if np.isfinite(err).any() else None})
        s = e + 1
    return spans


def summary(solution, traj, plan_status):
    """summary.json's ``task`` section: the kind and unit, the peak task error (where and
    when), and the unreachable spans of the static plan (``plan_status``)."""
    err = solution.task_error
    section = {"kind": traj.kind, "unit": UNITS[traj.kind], "peak_task_error": None,
               "unreachable_spans": unreachable_spans(solution, traj.lines, plan_status)}
    if np.isfinite(err).any():
        s = int(np.nanargmax(err))
        section["peak_task_error"] = {"max": float(err[s]), "line": int(traj.lines[s]), "t": float(solution.t[s]),
                                      "rms": float(np.sqrt(np.nanmean(np.square(err))))}
    return section
