"""The side panel's text: the run, the current sample (time, status, taut sets, tensions,
angle and task error, body wrench, the plant against the plan) and the legend."""

import numpy as np

from usrt import taut_sets
from usrt.viewer import scene


def _number(x, fmt):
    return "–" if x is None or not np.isfinite(x) else format(x, fmt)


def run_text(run):
    s = run.solution
    extras = [what for what, there in (("plant.csv", run.plant is not None), ("can_log.csv", run.can_log is not None))
              if there]
    return (f"**{run.name}**: {s.model} model, {len(s)} samples over {s.t[0]:g}..{s.t[-1]:g} s"
            + (f", {len(s.failed)} unsolved" if len(s.failed) else "")
            + (f"; with {' and '.join(extras)}" if extras else ""))


def sample_text(run, i, plant_index=None):
    """Markdown of sample ``i``; ``plant_index`` the plant cycle shown beside it."""
    s, p = run.solution, run.plant
    c = plant_index
    blocks = [f"**t = {s.t[i]:.4f} s**, sample {i + 1} of {len(s)} · {s.status[i]}"]
    solved = bool(s.solved[i])
    taut = []
    if solved and s.has_taut:
        taut.append(("planned" if p is not None else "", s.taut[i]))
    if c is not None:
        taut.append(("achieved", p.taut[c]))
    for what, mask in taut:
        pairs = taut_sets.to_text(mask[None], [True])[0]
        blocks.append(f"taut cables{' ' + what if what else ''}: "
                      + ", ".join(f"segment {k + 1} **{code}**" for k, code in enumerate(pairs)))
    rows = []
    if solved and np.isfinite(s.T[i]).any():
        rows += [(f"segment {k + 1}" + (" plan" if p is not None else ""), s.T[i, :, k]) for k in range(s.T.shape[2])]
        if s.params.mu_cable > 0:  # the cables are drawn by their tie-off tensions; the motors pull these
            rows += [(f"segment {k + 1} motor", s.motor_tensions[i, :, k]) for k in range(s.T.shape[2])]
    if c is not None:
        rows += [(f"segment {k + 1} plant", p.T[c, :, k]) for k in range(p.T.shape[2])]
    if rows:
        table = ["| tension, N | T1 | T2 | T3 |", "|---|---:|---:|---:|"]
        table += [f"| {name} | " + " | ".join(_number(x, ".2f") for x in T) + " |" for name, T in rows]
        blocks.append("\n".join(table))
    elif s.model == "kinematic":
        blocks.append("kinematic model: geometry only, no tensions")
    if np.isfinite(s.angle_error[i]):
        blocks.append(f"angle error {s.angle_error[i]:.4g} rad ({np.degrees(s.angle_error[i]):.3g}°)")
    if run.task_error is not None:
        unit = f" {run.task_error_unit}" if run.task_error_unit and run.task_error_unit != "-" else ""
        blocks.append(f"task error {_number(run.task_error[i], '.4g')}{unit}")
    if run.body_wrench is not None:
        F, M = run.body_wrench[i, :3], run.body_wrench[i, 3:]
        blocks.append("body wrench F = (" + ", ".join(_number(x, ".3g") for x in F) + ") N, M = ("
                      + ", ".join(_number(x, ".3g") for x in M) + ") N m")
    if p is not None:
        if c is None:
            blocks.append("plant: not running at this time")
        else:
            error = np.abs(p.q[c] - s.q[i]).max() if solved else np.nan
            blocks.append(f"plant at {p.t[c]:.4f} s: joint angles up to {_number(error, '.3g')} rad from the plan")
    return "\n\n".join(blocks)


def legend_html(run):
    peak = run.peak_tension()
    rows = []
    if run.solution.model == "kinematic" and run.plant is None:
        names = ", ".join(f"<span style='color:rgb{c}'>cable {j + 1}</span>" for j, c in enumerate(scene.CABLE_COLOURS))
        rows.append(f"cables: {names} (a kinematic run has no tensions)")
    else:
        rows.append(("cable tie-off tension" if run.solution.params.mu_cable > 0 else "cable tension")
                    + " 0 .. {:.3g} N".format(peak)
                    + f"<div style='height:8px;border-radius:3px;background:{scene.tension_gradient_css()}'></div>")
        rows.append(f"<span style='color:rgb{scene.SLACK_COLOUR}'>grey, dashed</span>: slack")
    rows.append("segment 1's cables wide, segment 2's narrow (they share the holes up to disk "
                f"{run.solution.params.tie_off[0]})")
    rows.append("green coils: extension springs; red dot: the tip, with its trace")
    if run.plant is not None:
        rows.append("solid: achieved (plant.csv); pale: planned (solution.csv)")
    if run.body_wrench is not None:
        rows.append("arrows at joint 1: the tail's force (blue) and moment (magenta) on the body")
    return "<div style='font-size:0.8em;line-height:1.5'>" + "<br>".join(rows) + "</div>"
