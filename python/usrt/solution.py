"""A solved trajectory: what :func:`usrt.run` returns, ``usrt-run`` writes and
:meth:`Solution.read` reads back.

Per sample: the shape ``q`` (rad), the cable tensions ``T`` (N, at the tie-off), the
tensions the motors pull ``motor_tensions`` (N: ``T`` through the routing holes' capstan
friction, ``T`` itself when ``mu_cable`` is 0) and the displacements ``delta`` (m) as
``(samples, 3, n_segments)`` arrays [cable j, segment k], the taut sets
(:mod:`usrt.taut_sets`), the status, the tail tip's position (m), the body wrench
``body_wrench`` ``(samples, 6)`` -- the tail's force (N) and moment (N m) on the body
carrying it, about o_1 in base axes (docs/model.md section 8; NaN throughout when read
from a folder written before solution.csv had it) --, on a floating body ``body``: its
``position`` ``(samples, 3)``, ``orientation`` ``(samples, 4)``, ``velocity`` and
``angular_velocity`` (:class:`usrt.BodyState`'s conventions; None otherwise), for the dynamic model
the joint velocities ``v`` (rad/s), and against what was commanded the angle error
(rad) or, for a task-space target, the task error ``task_error`` (m for a tip, rad for
directions; unit ``task_unit``). The ``summary`` dict is what ``summary.json`` holds.

The files of an output folder (``solution.csv``, ``setpoints.csv``, ``summary.json``,
the figures) carry the run's id and are written into a staging folder that replaces
the output folder when complete (:func:`usrt.atomic_files.staged_folder`): a folder is
always one whole run.
"""

import json
import os

import numpy as np

from usrt import taut_sets
from usrt.atomic_files import atomic_open, staged_folder, write_json
from usrt.csv_table import DEFAULT_DIGITS, check_columns, column_numbers, read_checked, run_comments, write_table
from usrt.errors import InputError
from usrt.trajectory_file import cable_columns, joint_columns

# "unreachable": a task target out of reach, solved in the least-squares sense (a shape all the same)
SOLVED = ("converged", "unreachable", "kinematic", "dynamic")
MODELS = ("kinematic", "static", "dynamic")

SOLUTION_CSV, SETPOINTS_CSV, SUMMARY_JSON = "solution.csv", "setpoints.csv", "summary.json"
WRENCH_COLUMNS = ("Fb_x", "Fb_y", "Fb_z", "Mb_x", "Mb_y", "Mb_z")
# a floating body's pose and twist (usrt.BodyState's conventions), key: columns, unit, meaning
BODY_COLUMNS = {
    "position": (("body_x", "body_y", "body_z"), "m", "floating body: o_1 in the world (x up)"),
    "orientation": (("body_qw", "body_qx", "body_qy", "body_qz"), "-",
                    "floating body: unit quaternion of R_b (world <- base), w x y z"),
    "velocity": (("body_vx", "body_vy", "body_vz"), "m/s", "floating body: velocity of o_1, world axes"),
    "angular_velocity": (("body_wx", "body_wy", "body_wz"), "rad/s", "floating body: angular velocity, base axes"),
}


def body_tilt(orientation):
    """rad: the angle of a floating body's up axis (base x) from the world's, per unit
    quaternion w, x, y, z (the last axis): R[0, 0] = 1 - 2 (y^2 + z^2)."""
    y, z = orientation[..., 2], orientation[..., 3]
    return np.arccos(np.clip(1.0 - 2.0 * (y * y + z * z), -1.0, 1.0))


def solution_units(n_links, n_segments, dynamic, task_unit=None, floating=False):
    """(column, unit, meaning) of every solution.csv column, in file order; task_error
    only for a task-space target (``task_unit`` m or rad), the body's pose and twist only
    on a floating body."""
    joints = joint_columns(n_links)
    rows = [("t", "s", "time")]
    rows += [(c, "rad", "joint angle (pitch phi, yaw theta)") for c in joints]
    if dynamic:
        rows += [("d" + c, "rad/s", "joint velocity (dynamic model)") for c in joints]
    rows += [(f"T{j}_{k}", "N", f"tension of cable j of segment k") for k in range(1, n_segments + 1)
             for j in range(1, 4)]
    rows += motor_tension_units(n_segments)
    rows += [(c, "m", "cable displacement (positive: paid out)") for c in cable_columns(n_segments)]
    rows += [(f"tip_{x}", "m", "tail tip (last disk centre), base frame") for x in "xyz"]
    rows += [(c, "N" if c.startswith("F") else "N m", "the tail's force / moment on the body about o_1, base axes")
             for c in WRENCH_COLUMNS]
    if floating:
        rows += [(c, unit, meaning) for columns, unit, meaning in BODY_COLUMNS.values() for c in columns]
    rows += [("angle_error", "rad", "largest |solved - commanded| joint angle (joint-angle input)")]
    if task_unit is not None:
        rows += [("task_error", task_unit, "distance of the achieved tip (m) or directions (rad, root sum of the "
                                          "segments' squared angles) from the target")]
    rows += [(f"pair_{k}", "cables", "taut cables of segment k (12: cables 1 and 2; 0: none; empty: unsolved)")
             for k in range(1, n_segments + 1)]
    rows += [("status", "-", "converged, kinematic, dynamic, or why the sample did not solve")]
    return rows


def motor_tension_units(n_segments):
    """The motor-tension columns of solution.csv (usrt 0.2: older files have none)."""
    return [(f"Tm{j}_{k}", "N", "tension at the motor of cable j of segment k (T{j}_{k} through the holes' "
             "friction)") for k in range(1, n_segments + 1) for j in range(1, 4)]


class Solution:
    """One solved trajectory (see the module's documentation for the arrays)."""

    def __init__(self, model, t, q, T, delta, taut, status, *, params, tip=None, v=None, q_des=None,
                 delta_des=None, angle_error=None, task_error=None, task_unit=None, body_wrench=None,
                 module=None, lines=None, source=None, summary=None, motor_tensions=None, body=None):
        if model not in MODELS:
            raise ValueError(f"model {model!r}: expected one of {', '.join(MODELS)}")
        self.model, self.params, self.module = model, params, module
        self.t = np.asarray(t, float)
        self.q = np.asarray(q, float)
        self.T = np.asarray(T, float)
        # None: the tie-off tensions (frictionless cables)
        self.motor_tensions = self.T.copy() if motor_tensions is None else np.asarray(motor_tensions, float)
        self.delta = np.asarray(delta, float)
        # None: the model has no taut sets (kinematic): no cable is known taut
        self.has_taut = taut is not None
        self.taut = np.asarray(taut, bool) if taut is not None else \
            np.zeros((len(self.t), self.T.shape[2], taut_sets.CABLES), dtype=bool)
        self.status = np.asarray(status, dtype=object)
        self.v = None if v is None else np.asarray(v, float)
        self.tip = np.full((len(self.t), 3), np.nan) if tip is None else np.asarray(tip, float)
        self.body_wrench = np.full((len(self.t), 6), np.nan) if body_wrench is None else \
            np.asarray(body_wrench, float)
        self.body = None if body is None else {k: np.asarray(body[k], float) for k in BODY_COLUMNS}
        self.q_des = None if q_des is None else np.asarray(q_des, float)
        self.delta_des = None if delta_des is None else np.asarray(delta_des, float)
        self.angle_error = np.full(len(self.t), np.nan) if angle_error is None else np.asarray(angle_error, float)
        self.task_error = None if task_error is None else np.asarray(task_error, float)
        self.task_unit = task_unit if task_error is not None else None
        self.lines = np.arange(len(self.t)) if lines is None else np.asarray(lines)
        self.source = source
        self.summary = {} if summary is None else summary
        self._setpoints = None

    def __len__(self):
        return len(self.t)

    def __repr__(self):
        span = f"{self.t[0]:g}..{self.t[-1]:g} s" if len(self.t) else "empty"
        return (f"usrt.Solution({self.model} model, {len(self)} samples over {span}, "
                f"{int((~self.solved).sum())} unsolved)")

    @property
    def solved(self):
        """(samples,) bool: the samples that solved."""
        return np.isin(self.status, SOLVED)

    @property
    def failed(self):
        """Indices of the samples that did not solve."""
        return np.nonzero(~self.solved)[0]

    @property
    def taut_sets(self):
        """The taut sets as the engine gives them: per sample a tuple per segment of the taut
        cables' numbers, None where unsolved or where the model has none (kinematic)."""
        return taut_sets.to_engine(self.taut, self.solved & self.has_taut)

    def pair_switches(self):
        """Changes of a segment's taut set between consecutive solved samples."""
        return taut_sets.switches(self.t, self.taut, self.solved) if self.has_taut else []

    # --- the motors' setpoints --------------------------------------------------------

    def setpoints(self):
        """The actuation module's setpoints at the samples (:class:`usrt.control.Setpoints`),
        None unless every sample solved (a motor is never sent a trajectory with holes).

        :raises SetpointLimitError: a setpoint beyond a motor limit, naming the line."""
        if self._setpoints is None and self.module is not None and len(self) and self.solved.all():
            # the motors hold what they pull: the tension at the motor, not at the tie-off
            Tm = self.motor_tensions
            tension = np.where(np.isfinite(Tm), Tm, 0.0)  # the kinematic model has none
            self._setpoints = self.module.setpoints(self.t, self.delta, tension, self.taut_sets, lines=self.lines)
        return self._setpoints

    def stream(self, config, **options):
        """A prepared CAN run of this solution (:class:`usrt.solution_stream.SolutionStream`:
        ``config`` is python-can's bus configuration, ``options`` sim, faults, seed,
        plant, rate, refuse_saturation, rt_priority, rt_cpus); ``.run(folder)`` streams it,
        ``.close()`` ends it.

        :raises InputError: the run is refused; nothing was sent."""
        from usrt.solution_stream import SolutionStream

        return SolutionStream(self, config, **options)

    # --- files ------------------------------------------------------------------------

    def columns(self):
        """(header, units, columns) of solution.csv."""
        S = self.T.shape[2]
        units = solution_units(self.params.n_links, S, self.v is not None, self.task_unit, self.body is not None)
        cols = [self.t] + list(self.q.T)
        if self.v is not None:
            cols += list(self.v.T)
        cols += [self.T[:, j, k] for k in range(S) for j in range(3)]
        cols += [self.motor_tensions[:, j, k] for k in range(S) for j in range(3)]
        cols += [self.delta[:, j, k] for k in range(S) for j in range(3)]
        cols += list(self.tip.T) + list(self.body_wrench.T)
        if self.body is not None:
            cols += [c for key in BODY_COLUMNS for c in self.body[key].T]
        cols.append(self.angle_error)
        if self.task_error is not None:
            cols.append(self.task_error)
        text = taut_sets.to_text(self.taut, self.solved & self.has_taut)
        cols += [text[:, k] for k in range(S)] + [self.status]
        return [u[0] for u in units], [u[1] for u in units], cols

    def _comment(self):
        source = self.summary.get("trajectory")
        return run_comments(self.summary, f"{self.model} model" + (f", {os.path.basename(source)}" if source else ""))

    def write_solution_csv(self, path, digits=DEFAULT_DIGITS, progress=None):
        header, units, cols = self.columns()
        with atomic_open(path) as f:
            write_table(f, header, units, cols, digits, comments=self._comment(), progress=progress)
        return path

    def write_setpoints_csv(self, path, digits=DEFAULT_DIGITS):
        """None (nothing written) unless every sample solved."""
        sp = self.setpoints()
        if sp is None:
            return None
        header, units, cols = sp.header()[:1], ["s"], [sp.t]
        for i, m in enumerate(sp.motors):
            header += [f"{m.name}_counts", f"{m.name}_velocity", f"{m.name}_torque"]
            units += ["counts", "rad/s", "N m"]
            cols += [sp.position[:, i].astype(float), sp.velocity[:, i], sp.torque[:, i]]
        with atomic_open(path) as f:
            write_table(f, header, units, cols, digits, comments=self._comment(),
                        integer=[h for h in header if h.endswith("_counts")])
        return path

    def write_into(self, folder, digits=DEFAULT_DIGITS, progress=None):
        """solution.csv and, when every sample solved, setpoints.csv into ``folder``;
        the paths written. ``progress(done, total)`` follows solution.csv's rows."""
        written = [self.write_solution_csv(os.path.join(folder, SOLUTION_CSV), digits, progress)]
        sp = self.write_setpoints_csv(os.path.join(folder, SETPOINTS_CSV), digits)
        return written + ([sp] if sp else [])

    def write_summary(self, folder, extra=None):
        """summary.json into ``folder``, listing the files there (itself included)."""
        summary = dict(self.summary, **(extra or {}))
        names = sorted(n for n in os.listdir(folder) if not n.startswith("."))
        summary["files"] = sorted(set(names) | {SUMMARY_JSON})
        self.summary = summary
        path = os.path.join(folder, SUMMARY_JSON)
        write_json(path, summary)
        return path

    def write_figures(self, folder, snapshots=None):
        """joint_angles.png, tensions.png, displacements.png, body_wrench.png, snapshots.png; their paths."""
        from usrt import plots

        title = f"{self.summary.get('name', 'trajectory')} ({self.model} model)"
        written = plots.time_histories(os.path.join(folder, ""), self, title)
        written.append(plots.snapshots(os.path.join(folder, "snapshots.png"), self,
                                       snapshots if snapshots is not None else default_instants(self.t), title))
        return written

    def write(self, folder, plot=False, snapshots=None, digits=DEFAULT_DIGITS):
        """Write the run into ``folder`` (made if missing; a previous run there is
        replaced whole, once the new one is complete): solution.csv, setpoints.csv when
        every sample solved, the figures with ``plot``, summary.json. Returns the paths.

        :raises InputError: ``folder`` cannot be an output folder (a file, not writable,
            another program's folder); nothing is written."""
        with staged_folder(folder) as stage:
            self.write_into(stage, digits)
            if plot:
                self.write_figures(stage, snapshots)
            self.write_summary(stage)
        return [os.path.join(folder, n) for n in self.summary["files"]]

    @classmethod
    def read(cls, folder):
        """The Solution a usrt-run output folder holds (solution.csv and summary.json),
        with the parameters of the run. The module and the setpoints are not read back.

        :raises InputError: a file is missing or malformed; the message names the file,
            and in solution.csv the column and the row."""
        from usrt import _core

        summary_path, csv_path = os.path.join(folder, SUMMARY_JSON), os.path.join(folder, SOLUTION_CSV)
        if not os.path.isfile(summary_path):
            raise InputError(f"{folder}: no {SUMMARY_JSON}: not a usrt-run output folder")
        try:
            with open(summary_path, encoding="utf-8") as f:
                summary = json.load(f)
        except (ValueError, UnicodeDecodeError) as e:
            raise InputError(f"{summary_path}: not JSON ({e})") from None
        if not isinstance(summary, dict):
            raise InputError(f"{summary_path}: not a usrt-run summary (no JSON object)")
        if "parameters" not in summary or "model" not in summary:
            raise InputError(f"{folder}: summary.json has no parameters: not the output of a usrt-run that "
                             f"records them (usrt {summary.get('usrt_version', 'before 0.1.0')})")
        params = _core.Parameters(**summary["parameters"])
        if not os.path.isfile(csv_path):
            raise InputError(f"{folder}: no {SOLUTION_CSV}: not a usrt-run output folder")
        _, units, header, cells = read_checked(csv_path)
        n, S = params.n_links, params.n_segments
        joints = joint_columns(n)
        task_unit = None
        if "task_error" in cells:
            task_unit = units[header.index("task_error")] if units and len(units) == len(header) else ""
        # optional columns: the body wrench's and the motor tensions' (a folder written before
        # them has none)
        has_motor = "Tm1_1" in cells
        optional = set(WRENCH_COLUMNS) | (set() if has_motor else {u[0] for u in motor_tension_units(S)})
        floating = BODY_COLUMNS["position"][0][0] in cells
        check_columns(csv_path, cells, [u[0] for u in solution_units(n, S, "d" + joints[0] in cells, task_unit,
                                                                     floating) if u[0] not in optional])
        get = lambda name: column_numbers(csv_path, name, cells[name])
        q = np.stack([get(c) for c in joints], axis=1)
        v = np.stack([get("d" + c) for c in joints], axis=1) if "d" + joints[0] in cells else None
        T = np.stack([np.stack([get(f"T{j}_{k}") for j in (1, 2, 3)]) for k in range(1, S + 1)], axis=-1)
        Tm = np.stack([np.stack([get(f"Tm{j}_{k}") for j in (1, 2, 3)]) for k in range(1, S + 1)], axis=-1) \
            if has_motor else T
        delta = np.stack([np.stack([get(f"d{j}_{k}") for j in (1, 2, 3)]) for k in range(1, S + 1)], axis=-1)
        taut_text = np.stack([cells[f"pair_{k}"] for k in range(1, S + 1)], axis=1)
        taut = taut_sets.from_text(taut_text) if summary["model"] != "kinematic" else None
        tip = np.stack([get(f"tip_{x}") for x in "xyz"], axis=1)
        wrench = None
        if any(c in cells for c in WRENCH_COLUMNS):
            missing = [c for c in WRENCH_COLUMNS if c not in cells]
            if missing:
                raise InputError(f"{csv_path}: the body wrench lacks column {missing[0]} (it has "
                                 f"{', '.join(c for c in WRENCH_COLUMNS if c in cells)})")
            wrench = np.stack([get(c) for c in WRENCH_COLUMNS], axis=1)
        body = {key: np.stack([get(c) for c in columns], axis=1) for key, (columns, _, _) in BODY_COLUMNS.items()} \
            if floating else None
        return cls(summary["model"], get("t"), q, np.moveaxis(T, 0, 1), np.moveaxis(delta, 0, 1), taut,
                   cells["status"], params=params, tip=tip, v=v, angle_error=get("angle_error"),
                   task_error=get("task_error") if task_unit is not None else None, task_unit=task_unit,
                   body_wrench=wrench, source=summary.get("trajectory"), summary=summary,
                   motor_tensions=np.moveaxis(Tm, 0, 1), body=body)


def default_instants(t):
    """Start, middle and end of the trajectory."""
    return [float(t[0]), float(t[0] + 0.5 * (t[-1] - t[0])), float(t[-1])]
