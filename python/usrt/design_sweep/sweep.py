"""A design sweep: every design of a design file (:mod:`usrt.design_sweep.design_file`)
on every trajectory, each one :func:`usrt.run`, summed up in a row -- the design's inputs,
then peak tensions, peak body moment and force, tracking error, and whether the motors
and joints could do it (``feasible``, with the reason when not).

Each run is an independent task (:mod:`usrt.fan_out`): its parameters and module travel
as plain fields and the worker rebuilds them. A run that raises is a row with
``status = "error"`` and the error; the others go on."""

import math
import os
import numpy as np

from usrt.capability.motor_limits import bend_angles
from usrt.errors import InputError
from usrt.fan_out import run_all
from usrt.plain_form import module_fields, module_from, parameters_fields
from usrt.result_table import ResultTable, column_type, digest, table_file

OUTCOME_COLUMNS = ["status", "feasible", "reason", "failed_samples", "peak_tension_N", "peak_moment_Nm",
                   "peak_force_N", "tracking_error_rad", "tracking_rms_rad", "runtime_s", "error"]
RESULTS_CSV = "results.csv"
# the outcome's types in a Parquet table; the inputs' follow their values (result_table.column_type)
OUTCOME_TYPES = {"status": "str", "feasible": "bool", "reason": "str", "failed_samples": "int", "error": "str",
                 **{c: "float" for c in OUTCOME_COLUMNS if c.endswith(("_N", "_Nm", "_rad", "_s"))}}


def _input_columns(design):
    return [name for _, name in design.fields]


def columns(design):
    return ["run", "key", "design", "trajectory"] + _input_columns(design) + OUTCOME_COLUMNS


def column_types(design):
    """Each column's type in a Parquet table: the inputs' from the values the designs take."""
    designs = design.designs()
    inputs = {name: column_type([d[(section, name)] for d in designs]) for section, name in design.fields}
    return {"run": "int", "key": "str", "design": "int", "trajectory": "str", **inputs, **OUTCOME_TYPES}


def _apply(design, choice):
    """The Parameters fields, springs choice and module of one design.

    :raises InputError: naming the design's field whose value the parameters or the module refuse."""
    from usrt import _core
    from usrt.run_trajectory import actuation_module
    from usrt.parameter_file import load_parameters

    base = load_parameters(design.params) if design.params else _core.Parameters()
    fields = parameters_fields(base)
    springs = None
    module = actuation_module(design.module, base.n_segments)
    for (section, name), value in choice.items():
        where = f"{os.path.basename(design.path)}: [{section}] {name} = {value!r}"
        if section == "parameters" and name == "springs":
            from usrt.run_trajectory import SPRING_CHOICES

            if value not in SPRING_CHOICES:
                raise InputError(f"{where}: expected one of {', '.join(SPRING_CHOICES)}")
            springs = value
        elif section == "parameters":
            per_link = isinstance(fields[name], list) and not isinstance(value, list)
            fields[name] = [value] * len(fields[name]) if per_link else value
        elif name in ("slack_margin", "slack_ramp"):
            setattr(module, name, value)
        else:
            for m in module.motors:
                setattr(m, name, value)
    try:
        params = _core.Parameters(**fields)
        module.validate(params.n_segments)
    except ValueError as e:
        raise InputError(f"{os.path.basename(design.path)}: a design is refused: {e}") from None
    return parameters_fields(params), springs, module


def tasks(design):
    """``[(run, task)]``, run-major by design then trajectory.

    :raises InputError: a design the parameters or module refuse."""
    rtol = design.rtol if design.model == "dynamic" else None
    atol = design.atol if design.model == "dynamic" else None
    out = []
    for d, choice in enumerate(design.designs()):
        params, springs, module = _apply(design, choice)
        inputs = {name: value for (_, name), value in choice.items()}
        for trajectory in design.trajectories:
            run = len(out)
            task = {"trajectory": trajectory, "model": design.model, "params": params, "springs": springs,
                    "module": module_fields(module), "rtol": rtol, "atol": atol}
            task["key"] = digest(task)
            task.update(run=run, design=d, inputs=inputs)
            out.append((run, task))
    return out


def sweep_run(task):
    """One design on one trajectory: its row (without the input columns' key, added by the caller)."""
    from usrt import _core, run
    from usrt.control.actuation_module import SetpointLimitError

    params = _core.Parameters(**task["params"])
    sol = run(task["trajectory"], model=task["model"], params=params, springs=task["springs"],
              module=module_from(task["module"]), rtol=task["rtol"], atol=task["atol"])
    s = sol.summary
    reasons = []
    if len(sol.failed):
        failure = s["solver"].get("failure", {}).get("message")
        reasons.append(f"{len(sol.failed)} samples unsolved from t = {sol.t[sol.failed[0]]:g} s"
                       + (f" ({failure})" if failure else ""))
    else:
        try:
            sol.setpoints()
        except SetpointLimitError as e:
            reasons.append(str(e))
        ok = np.isfinite(sol.q).all(axis=1)
        if ok.any():
            beta = bend_angles(sol.q[ok], sol.params.n_links)
            if beta.max() > sol.params.beta_lim:
                i = int(np.argmax(beta.max(axis=0)))
                reasons.append(f"joint {i + 1} bends {math.degrees(beta.max()):.3f} deg, past its stop at "
                               f"{math.degrees(sol.params.beta_lim):.3f} deg")
    peaks = [v for v in s["peak_tension_N"].values() if v is not None]
    error = s.get("angle_error_rad", {})
    return {"status": "ok", "feasible": not reasons, "reason": "; ".join(reasons), "failed_samples": len(sol.failed),
            "peak_tension_N": max(peaks) if peaks else math.nan,
            "peak_moment_Nm": _number(s["body_wrench"]["peak_moment_Nm"]),
            "peak_force_N": _number(s["body_wrench"]["peak_force_N"]),
            "tracking_error_rad": _number(error.get("max")), "tracking_rms_rad": _number(error.get("rms")),
            "runtime_s": s["runtime_s"], "error": ""}


def _number(v):
    return math.nan if v is None else float(v)


def _row(task, outcome, error=None):
    row = {"run": task["run"], "key": task["key"], "design": task["design"],
           "trajectory": os.path.basename(task["trajectory"])}
    row.update(task["inputs"])
    if error is None:
        row.update(outcome)
    else:
        row.update({c: math.nan for c in OUTCOME_COLUMNS})
        row.update(status="error", feasible=False, reason="", failed_samples="", runtime_s=math.nan, error=error)
    return row


def sweep(design, out, workers=None, scheduler=None, progress=None, flush_every=1.0, blas_threads=None):
    """Run ``design`` (a Design), writing the table as runs complete -- ``out`` when it names a
    .csv or .parquet file, else ``out``/results.csv; runs already in that table with the
    same inputs are not run again (``blas_threads``: each run's, :func:`usrt.fan_out.run_all`).
    Returns the ResultTable and how many runs it skipped.

    :raises InputError: a design refused, a table of another sweep, Parquet without pyarrow."""
    path = table_file(out, RESULTS_CSV)
    types = column_types(design)
    work = tasks(design)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    table = ResultTable(path, columns(design), index="run", flush_every=flush_every, types=types)
    done = table.resume([t["key"] for _, t in work])
    by_run = dict(work)
    pending = [(r, t) for r, t in work if t["key"] not in done]
    # a finished row keeps its place even if the design file's order changed
    for r, t in work:
        if t["key"] in done:
            table.rows[t["key"]]["run"] = str(r)
    try:
        for outcome in run_all(sweep_run, pending, workers=workers, scheduler=scheduler, progress=progress,
                               blas_threads=blas_threads):
            task = by_run[outcome.key]
            table.add(_row(task, outcome.value, outcome.error))
    finally:
        table.flush()
    return table, len(work) - len(pending)
