"""The capability envelope: for each frequency and bending direction, the largest
sinusoidal cable-space motion (:mod:`usrt.capability.sinusoid`) the motors can follow
within their torque, speed, acceleration and position limits and the joints within their
stops, found by dynamic simulation, with the body moment it makes, the tip's amplitude and the
constraint that stops it going further.

The amplitudes are searched over the given, increasing list (:func:`largest_feasible`): an
amplitude is feasible when every constraint's fraction of its limit is at most 1 and the
simulation succeeds. A coarse scan over the whole list (every ``step``-th amplitude and the
largest) finds the first infeasible one; bisection between it and the feasible scan point
below it finds the limit. The limit is the top of the run of feasible amplitudes from the
smallest: where a scanned amplitude above it is feasible again (feasibility is not monotone
in amplitude there: a resonance, a taut-set change), the row says so in
``feasible_above_deg`` rather than taking either answer silently. The limiting constraint
is the one the next amplitude up breaks ("none": the largest amplitude given is feasible;
"simulation": the dynamic model failed there).

Each (frequency, direction) cell is an independent task (:mod:`usrt.fan_out`)."""

import math
from dataclasses import asdict, dataclass, field
from typing import Dict, List

import numpy as np

from usrt.capability import motor_limits, sinusoid
from usrt.errors import InputError, SimulationError
from usrt.fan_out import run_all
from usrt.plain_form import module_fields, module_from, parameters_fields
from usrt.result_table import digest

COLUMNS = (["cell", "key", "frequency_hz", "direction_deg", "status", "amplitude_deg", "cable_amplitude_m",
            "peak_moment_Nm", "rms_moment_Nm", "peak_total_moment_Nm", "tip_amplitude_m", "limiting",
            "limiting_detail", "feasible_above_deg"] + [f"{c}_use" for c in motor_limits.CONSTRAINTS] +
           ["simulations", "error"])
# the columns' types in a Parquet table (:class:`usrt.result_table.ResultTable`); the rest are numbers
_TEXT = ("key", "status", "limiting", "limiting_detail", "feasible_above_deg", "error")
TYPES = {c: ("str" if c in _TEXT else "int" if c in ("cell", "simulations") else "float") for c in COLUMNS}


@dataclass
class Search:
    """Where :func:`largest_feasible` stopped, as indices into the amplitudes."""

    limit: int              # the largest feasible amplitude of the run from the smallest (-1: none)
    breaks: int             # the first infeasible one, limit + 1 (n: every one is feasible)
    tried: Dict[int, bool]  # every amplitude tried, feasible or not
    feasible_above: List[int] = field(default_factory=list)  # tried above ``breaks`` and feasible


def largest_feasible(n, feasible, step=None):
    """Search amplitudes 0..n-1 (increasing) with ``feasible(i)`` (each called at most once):
    a coarse scan of every ``step``-th one (default about sqrt(n)) and the last, all of them,
    then bisection between the first infeasible one and the scan point below it. Between two
    scan points feasibility is taken to be monotone; across the whole list it is checked."""
    if n < 1:
        raise ValueError("no amplitudes to search")
    step = step or max(1, int(round(math.sqrt(n))))
    tried = {}

    def ok(i):
        if i not in tried:
            tried[i] = bool(feasible(i))
        return tried[i]

    scan = sorted(set(range(step - 1, n, step)) | {n - 1})
    for i in scan:
        ok(i)
    hi = next((i for i in scan if not tried[i]), n)
    lo = max((i for i in scan if i < hi), default=-1)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return Search(limit=lo, breaks=hi, tried=tried, feasible_above=sorted(i for i, f in tried.items() if f and i > hi))


def envelope_cell(task):
    """One (frequency, direction) cell: a row of COLUMNS (its numbers SI but the angles, in degrees)."""
    from usrt import _core, Tail

    tail = Tail(_core.Parameters(**task["params"]))
    module = module_from(task["module"])
    cycles = sinusoid.Cycles(**task["cycles"])
    options = _core.SimulationOptions(rtol=task["rtol"], atol=task["atol"])
    amplitudes = task["amplitudes"]
    f, d = task["frequency_hz"], task["direction"]
    tried = {}

    def attempt(i):
        if i not in tried:
            try:
                run = sinusoid.simulate(tail, module, f, d, amplitudes[i], cycles, options, task["motion"])
                name, broken = motor_limits.binding(run.usage)
                tried[i] = (run, name if broken else None, None)
            except SimulationError as e:
                tried[i] = (None, "simulation", str(e))
        return tried[i]

    search = largest_feasible(len(amplitudes), lambda i: attempt(i)[1] is None)
    lo, hi = search.limit, search.breaks
    row = {c: None for c in COLUMNS}
    row.update(cell=task["cell"], key=task["key"], frequency_hz=f, direction_deg=math.degrees(d), status="ok",
               simulations=len(tried), error="",
               feasible_above_deg=" ".join(f"{math.degrees(amplitudes[i]):g}" for i in search.feasible_above))
    if hi == len(amplitudes):
        row.update(limiting="none", limiting_detail=f"the largest amplitude given, {math.degrees(amplitudes[-1]):g} "
                   "deg, is feasible")
    else:
        run, name, message = attempt(hi)
        if name == "simulation":
            row.update(limiting="simulation", limiting_detail=f"at {math.degrees(amplitudes[hi]):g} deg: {message}")
        else:
            u = run.usage[name]
            row.update(limiting=name, limiting_detail=f"at {math.degrees(amplitudes[hi]):g} deg: {u['where']} "
                       f"{u['value']:.4g} {u['unit']} against {u['limit']:.4g}")
    if lo < 0:
        row.update(amplitude_deg=math.nan, cable_amplitude_m=math.nan, peak_moment_Nm=math.nan,
                   rms_moment_Nm=math.nan, peak_total_moment_Nm=math.nan, tip_amplitude_m=math.nan,
                   **{f"{c}_use": math.nan for c in motor_limits.CONSTRAINTS})
        return row
    run = attempt(lo)[0]
    row.update(amplitude_deg=math.degrees(amplitudes[lo]), cable_amplitude_m=run.cable_amplitude,
               peak_moment_Nm=run.peak_moment, rms_moment_Nm=run.rms_moment,
               peak_total_moment_Nm=run.peak_total_moment, tip_amplitude_m=run.tip_amplitude,
               **{f"{c}_use": run.usage[c]["fraction"] for c in motor_limits.CONSTRAINTS})
    return row


@dataclass
class Envelope:
    """The envelope's rows (COLUMNS, one per frequency x direction, frequency-major) and
    the settings they came from."""

    rows: List[Dict] = field(default_factory=list)
    settings: Dict = field(default_factory=dict)

    def column(self, name):
        return np.array([r[name] for r in self.rows], dtype=object if name in _TEXT else float)

    def grid(self, name):
        """(frequencies, directions) array of a numeric column."""
        nf, nd = len(self.settings["frequencies_hz"]), len(self.settings["directions_deg"])
        return self.column(name).reshape(nf, nd)


def _checked(name, values, positive=True, increasing=False):
    a = np.atleast_1d(np.asarray(values, dtype=float)) if not isinstance(values, str) else None
    if a is None or a.ndim != 1 or not len(a) or not np.isfinite(a).all():
        raise InputError(f"{name}: expected a non-empty list of finite numbers, got {values!r}")
    if positive and (a <= 0).any():
        raise InputError(f"{name}: every value must be > 0, got {a[a <= 0][0]:g}")
    if increasing and (np.diff(a) <= 0).any():
        raise InputError(f"{name}: must be strictly increasing (the search bisects it)")
    return a


def tasks(params, module, frequencies, directions, amplitudes, cycles=None, rtol=1e-8, atol=1e-10, motion="cable"):
    """The cells' tasks, ``[(cell, task)]``: plain values (see :mod:`usrt.fan_out`)."""
    if motion not in sinusoid.MOTIONS:
        raise InputError(f"motion {motion!r}: expected one of {', '.join(sinusoid.MOTIONS)}")
    f = _checked("frequencies", frequencies)
    d = _checked("directions", directions, positive=False)
    a = _checked("amplitudes", amplitudes, increasing=True)
    cycles = cycles or sinusoid.Cycles()
    for name, value, least in (("ramp", cycles.ramp, 0.0), ("measure", cycles.measure, 0.0)):
        if not (math.isfinite(value) and value > least):
            raise InputError(f"cycles: {name} must be a number of periods > 0, got {value!r}")
    if not (math.isfinite(cycles.settle) and cycles.settle >= 0):
        raise InputError(f"cycles: settle must be a number of periods >= 0, got {cycles.settle!r}")
    if isinstance(cycles.samples, bool) or not isinstance(cycles.samples, int) or cycles.samples < 8:
        raise InputError(f"cycles: samples must be a whole number of output samples a period >= 8, got "
                         f"{cycles.samples!r}")
    if a[-1] >= math.pi / 2:
        raise InputError(f"amplitudes: {a[-1]:g} rad is a bend of each joint past 90 degrees")
    common = {"params": parameters_fields(params), "module": module_fields(module), "amplitudes": a.tolist(),
              "cycles": asdict(cycles), "rtol": float(rtol), "atol": float(atol), "motion": motion}
    out = []
    for i, fi in enumerate(f):
        for j, dj in enumerate(d):
            task = dict(common, frequency_hz=float(fi), direction=float(dj))
            task["key"] = digest(task)
            task["cell"] = i * len(d) + j
            out.append((task["cell"], task))
    return out


def envelope(params=None, module=None, frequencies=(0.5, 1.0, 2.0, 4.0), directions=(0.0, math.pi / 2),
             amplitudes=None, cycles=None, rtol=1e-8, atol=1e-10, workers=0, scheduler=None, progress=None,
             table=None, motion="cable", blas_threads=None):
    """The capability envelope of the tail (``params``: Parameters, default the spec's)
    on ``module`` (an ActuationModule, default six default motors), at ``frequencies``
    (Hz) x bending ``directions`` (rad, from up towards positive theta, see
    :func:`usrt.capability.small_signal.bend_direction`), searching ``amplitudes`` (a, rad,
    increasing; default 1 to 33 degrees by 2): the cables' motion a sin(2 pi f t) J(0) n is
    that of a bend of a per joint to first order (:func:`usrt.capability.sinusoid.pattern`);
    ``motion="joint"`` plays that bend itself, mapped into the cables by the kinematics.

    ``rtol``, ``atol``: the dynamic model's tolerances, tighter than usrt.run's defaults: the
    taut-set switches of a fast bend continue at them where they stop at 1e-6.
    ``workers``/``scheduler``: where the cells run (:func:`usrt.fan_out.run_all`; default
    serially, here). ``table``: a :class:`usrt.result_table.ResultTable` the rows are written
    to as they complete, and whose finished rows are not run again. ``blas_threads``: each
    cell's (:func:`usrt.fan_out.run_all`).

    :raises InputError: a bad list or setting.
    """
    from usrt import _core
    from usrt.run_trajectory import actuation_module

    params = _core.Parameters() if params is None else params
    module = actuation_module(module, params.n_segments)
    if amplitudes is None:
        amplitudes = np.radians(np.arange(1.0, 35.0, 2.0))
    work = tasks(params, module, frequencies, directions, amplitudes, cycles, rtol, atol, motion)
    done = table.resume([t["key"] for _, t in work]) if table is not None else set()
    rows = {}
    if table is not None:
        for cell, task in work:
            if task["key"] in done:
                table.rows[task["key"]]["cell"] = str(cell)   # (its place in this grid)
                rows[cell] = _typed(table.typed(table.rows[task["key"]]))
    pending = [(c, t) for c, t in work if c not in rows]
    by_cell = dict(work)
    try:
        for outcome in run_all(envelope_cell, pending, workers=workers, scheduler=scheduler, progress=progress,
                               blas_threads=blas_threads):
            row = outcome.value if outcome.error is None else _failed_row(by_cell[outcome.key], outcome.error)
            rows[outcome.key] = row
            if table is not None:
                table.add(row)
    finally:
        if table is not None:
            table.flush()
    settings = {"frequencies_hz": [float(x) for x in np.atleast_1d(frequencies)],
                "directions_deg": [math.degrees(x) for x in np.atleast_1d(directions)],
                "amplitudes_deg": [math.degrees(x) for x in np.atleast_1d(amplitudes)],
                "cycles": asdict(cycles or sinusoid.Cycles()), "rtol": rtol, "atol": atol, "motion": motion}
    return Envelope(rows=[rows[c] for c, _ in work], settings=settings)


def _failed_row(task, error):
    row = {c: math.nan for c in COLUMNS}
    row.update(cell=task["cell"], key=task["key"], frequency_hz=task["frequency_hz"],
               direction_deg=math.degrees(task["direction"]), status="error", limiting="", limiting_detail="",
               feasible_above_deg="", simulations=0, error=error)
    return row


def _typed(row):
    """A row as read back from the table (:meth:`ResultTable.typed`), its missing numbers NaN."""
    return {c: (math.nan if v is None and TYPES[c] == "float" else v) for c, v in row.items()}
