"""What the viewer shows of one run: the solution and, when the run has them, the body
wrench and task error per sample, the plant's achieved motion (``plant.csv``) and the
drives' commanded and actual positions (``can_log.csv``).

:func:`read_folder` reads a ``usrt-run`` output folder; :class:`ViewedRun` also wraps a
:class:`usrt.Solution` held in memory. Every file is checked before a server starts: a
missing or malformed one raises :class:`usrt.InputError` naming the file, the column and
the row.
"""

import os

import numpy as np

from usrt.csv_table import column_numbers, read_checked
from usrt.errors import InputError
from usrt.solution import SOLUTION_CSV, Solution
from usrt.trajectory_file import joint_columns

PLANT_CSV, CAN_LOG_CSV = "plant.csv", "can_log.csv"
TASK_ERROR_COLUMN = "task_error"
# a plant cable pulls when its tension is above this (N); the elastic law gives 0 when slack
PLANT_TAUT_TENSION = 1e-9


class PlantTrace:
    """The tail behind the drives (plant.csv), on the trajectory's time axis: ``t``
    (cycles,) s, ``q`` (cycles, 2 n) rad, ``T`` (cycles, 3, n_segments) N."""

    def __init__(self, t, q, T):
        self.t, self.q, self.T = np.asarray(t, float), np.asarray(q, float), np.asarray(T, float)
        self.period = float(np.median(np.diff(self.t))) if len(self.t) > 1 else 0.0
        self.taut = np.moveaxis(self.T > PLANT_TAUT_TENSION, 1, 2)  # (cycles, n_segments, 3): the cables that pull

    def index_at(self, t):
        """The cycle nearest to ``t``, None outside the plant's span (by more than one
        cycle): the tail is not drawn where the plant did not run."""
        i = nearest(self.t, t)
        return i if abs(self.t[i] - t) <= max(self.period, 1e-12) else None


class CanLog:
    """can_log.csv per motor: ``motors`` (names, in the log's order), ``t`` (cycles,)
    module time, s, ``commanded`` and ``actual`` (cycles, motors) counts (NaN where a
    drive reported nothing), ``offset`` the module time at which the trajectory's first
    sample was reached (None when the stream never started): trajectory time is
    ``t - offset``."""

    def __init__(self, motors, t, commanded, actual, offset):
        self.motors, self.t, self.commanded, self.actual, self.offset = motors, t, commanded, actual, offset


class ViewedRun:
    """A solution and what came with it (each None when absent): ``body_wrench``
    (samples, 6) ``[Fx, Fy, Fz, Mx, My, Mz]`` N and N m, ``task_error`` (samples,),
    ``plant`` a :class:`PlantTrace`, ``can_log`` a :class:`CanLog`; ``name`` titles it,
    ``source`` (the file it came from) is what an error names."""

    def __init__(self, solution, body_wrench=None, task_error=None, plant=None, can_log=None, name=None,
                 task_error_unit="", source=None):
        where = source or name or "the solution"
        if len(solution) == 0:
            raise InputError(f"{where}: no samples to show")
        t = solution.t
        if not np.all(np.isfinite(t)):
            raise InputError(f"{where}: column t, row {_first(~np.isfinite(t))}: not a number")
        if len(t) > 1 and not np.all(np.diff(t) > 0):
            raise InputError(f"{where}: column t, row {_first(np.diff(t) <= 0) + 1}: time does not increase")
        self.solution, self.plant, self.can_log = solution, plant, can_log
        self.body_wrench = None if body_wrench is None else _per_sample(body_wrench, len(t), (6,), "body_wrench")
        self.task_error = None if task_error is None else _per_sample(task_error, len(t), (), "task_error")
        self.task_error_unit = task_error_unit
        self.name = name or solution.summary.get("name") or "usrt run"

    @classmethod
    def of(cls, solution, plant=None, can_log=None, body_wrench=None, task_error=None):
        """A solution in memory; ``plant`` and ``can_log`` may be the paths of a
        plant.csv and a can_log.csv; the body wrench defaults to the solution's."""
        if body_wrench is None:
            body_wrench = known_wrench(solution)
        run = cls(solution, body_wrench, task_error)
        if plant is not None and not isinstance(plant, PlantTrace):
            plant = read_plant(plant, solution.params)
        if can_log is not None and not isinstance(can_log, CanLog):
            can_log = read_can_log(can_log)
        run.plant, run.can_log = plant, can_log
        return run

    @property
    def t(self):
        return self.solution.t

    def index_at(self, t):
        """The sample nearest to ``t``."""
        return nearest(self.solution.t, t)

    def peak_tension(self):
        """The largest tension of the run, solution and plant (N); 0 when none is known."""
        peaks = [np.nanmax(x) for x in (self.solution.T, None if self.plant is None else self.plant.T)
                 if x is not None and np.isfinite(x).any()]
        return float(max(peaks)) if peaks else 0.0


def nearest(t, x):
    """Index of the element of the increasing ``t`` nearest to ``x``."""
    i = int(np.searchsorted(t, x))
    if i <= 0:
        return 0
    if i >= len(t):
        return len(t) - 1
    return i if t[i] - x < x - t[i - 1] else i - 1


def read_folder(folder):
    """The :class:`ViewedRun` of a ``usrt-run`` output folder: solution.csv and
    summary.json, plant.csv and can_log.csv when present.

    :raises InputError: not a folder, no solution.csv, or a file that is malformed; the
        message names it."""
    folder = os.fspath(folder)
    if not os.path.isdir(folder):
        raise InputError(f"{folder}: no such folder" if not os.path.exists(folder) else
                         f"{folder}: not a folder (usrt-view takes a usrt-run output folder)")
    if not os.path.isfile(os.path.join(folder, SOLUTION_CSV)):
        raise InputError(f"{folder}: no {SOLUTION_CSV}: not a usrt-run output folder")
    solution = Solution.read(folder)
    task_error, unit = _task_error(os.path.join(folder, SOLUTION_CSV))
    name = solution.summary.get("name") or os.path.basename(os.path.abspath(folder))
    run = ViewedRun(solution, known_wrench(solution), task_error, name=name, task_error_unit=unit,
                    source=os.path.join(folder, SOLUTION_CSV))
    plant_path, log_path = os.path.join(folder, PLANT_CSV), os.path.join(folder, CAN_LOG_CSV)
    if os.path.exists(plant_path):
        run.plant = read_plant(plant_path, solution.params)
    if os.path.exists(log_path):
        run.can_log = read_can_log(log_path)
    return run


def known_wrench(solution):
    """The solution's body wrench (solution.csv's Fb_x..Mb_z), None where it has none: a
    Solution without one (a folder written before usrt-run wrote them) holds NaN throughout."""
    w = getattr(solution, "body_wrench", None)
    return w if w is not None and np.isfinite(w).any() else None


def _task_error(path):
    """The task error column of solution.csv and its unit, when it has one (only then is
    the table read a second time)."""
    with open(path, encoding="utf-8-sig") as f:
        header = next((line for line in f if not line.startswith("#")), "").strip().split(",")
    if TASK_ERROR_COLUMN not in header:
        return None, ""
    _, units, header, cells = read_checked(path)
    unit = units[header.index(TASK_ERROR_COLUMN)] if units and len(units) == len(header) else ""
    return column_numbers(path, TASK_ERROR_COLUMN, cells[TASK_ERROR_COLUMN]), unit


def _table(path, required):
    cells = read_checked(path, required)[3]
    if not len(cells[required[0]]):
        raise InputError(f"{path}: no rows")
    return cells


def read_plant(path, params):
    """plant.csv (the tail behind the drives) on the trajectory's time axis; its rows
    without one (before the stream reached its first sample there is none) are left out.

    :raises InputError: a missing column, a cell that is not a number, no trajectory times."""
    path = os.fspath(path)
    joints = joint_columns(params.n_links)
    tensions = [f"T{j}_{k}" for k in range(1, params.n_segments + 1) for j in (1, 2, 3)]
    cells = _table(path, ["t", "t_trajectory"] + joints + tensions)
    t = column_numbers(path, "t_trajectory", cells["t_trajectory"])
    q = np.stack([column_numbers(path, c, cells[c]) for c in joints], axis=1)
    T = np.stack([column_numbers(path, c, cells[c]) for c in tensions], axis=1)
    rows = np.nonzero(np.isfinite(t))[0]  # 0-based data rows
    if not len(rows):
        raise InputError(f"{path}: no row has a t_trajectory (the stream never reached the trajectory's "
                         f"first sample): nothing to set beside the plan")
    t, q, T = t[rows], q[rows], T[rows]
    if len(t) > 1 and not np.all(np.diff(t) > 0):
        raise InputError(f"{path}: t_trajectory does not increase at row {rows[_first(np.diff(t) <= 0)] + 1}")
    bad = ~np.isfinite(q).all(axis=1)
    if bad.any():
        raise InputError(f"{path}: row {rows[_first(bad) - 1] + 1}: a joint angle is empty")
    S = params.n_segments
    return PlantTrace(t, q, T.reshape(len(t), S, 3).transpose(0, 2, 1))


def read_can_log(path):
    """can_log.csv per motor. The trajectory's first sample is reached one cycle after
    the first ``stream`` cycle sent it (as plant.csv's ``t_trajectory`` counts).

    :raises InputError: a missing column, a cell that is not a number, a cycle without
        a row for every motor."""
    path = os.fspath(path)
    cells = _table(path, ["cycle", "t", "phase", "motor", "commanded_counts", "actual_counts"])
    motors = list(dict.fromkeys(cells["motor"]))
    m = len(motors)
    n = len(cells["motor"])
    if n % m or any(list(cells["motor"][i:i + m]) != motors for i in range(0, n, m)):
        raise InputError(f"{path}: a cycle without one row for each motor ({', '.join(motors)}), in order")
    t = column_numbers(path, "t", cells["t"])[::m]
    commanded = column_numbers(path, "commanded_counts", cells["commanded_counts"]).reshape(-1, m)
    actual = column_numbers(path, "actual_counts", cells["actual_counts"]).reshape(-1, m)
    stream = np.nonzero(cells["phase"][::m] == "stream")[0]
    offset = None
    if len(stream):
        period = float(t[1] - t[0]) if len(t) > 1 else 0.0
        offset = float(t[stream[0]]) + period
    return CanLog(motors, t, commanded, actual, offset)


def _per_sample(x, n, shape, name):
    x = np.asarray(x, float)
    if x.shape != (n,) + shape:
        raise InputError(f"{name}: expected shape {(n,) + shape}, got {x.shape}")
    return x


def _first(mask):
    return int(np.nonzero(mask)[0][0]) + 1
