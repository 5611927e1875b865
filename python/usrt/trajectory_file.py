"""Reading trajectory CSV files for ``usrt-run`` (``-`` for standard input).

A file has a header row, then one row per sample, comma-separated (a UTF-8 byte-order
mark, as spreadsheet exports write, is ignored); lines starting with ``#`` are comments.
Column ``t`` (s, finite, strictly increasing) and either

* the desired joint angles ``phi1..phiN, theta1..thetaN`` (rad; ``phi1_deg`` etc. in
  degrees), or
* prescribed cable displacements ``d{j}_{k}`` (m, cable j of segment k): all of them,
  or exactly two per segment (those two are then the tensioned pair).

Any other column is an error. Errors are :class:`usrt.errors.TrajectoryError` with the
file, line, column and value. The numbers are parsed by NumPy in one pass; a file it
refuses is read again cell by cell to name the first bad one.
"""

import csv
import io
import math
import os
import sys
from dataclasses import dataclass, field

import numpy as np

from usrt import taut_sets
from usrt.errors import TrajectoryError

STDIN = "-"


@dataclass
class TrajectoryFile:
    """A sampled trajectory as read from a file: ``t`` (steps,), and ``q_des`` (steps,
    nq) or ``delta_des`` (steps, 3, n_segments) with ``prescribed`` (3, n_segments)
    saying which cables; ``lines`` the file line of each sample."""

    path: str
    t: np.ndarray
    kind: str  # "q" or "delta"
    q_des: np.ndarray = None
    delta_des: np.ndarray = None
    prescribed: np.ndarray = None
    lines: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    @property
    def name(self):
        return "stdin" if self.path == STDIN else os.path.splitext(os.path.basename(self.path))[0]

    @property
    def label(self):
        """How messages name the file."""
        return "<stdin>" if self.path == STDIN else os.path.basename(self.path)

    def taut_prescribed(self):
        """The taut-set mask (n_segments, 3) when only two cables per segment are
        prescribed (those are taut throughout), else None."""
        if self.kind != "delta" or self.prescribed.all():
            return None
        return self.prescribed.T.copy()

    def taut(self):
        """The engine's taut sets of :meth:`taut_prescribed` (e.g. ((2, 3), (1, 2))), else None."""
        taut = self.taut_prescribed()
        return None if taut is None else taut_sets.to_engine(taut[None])[0]


def joint_columns(n_links):
    return [f"phi{i}" for i in range(1, n_links + 1)] + [f"theta{i}" for i in range(1, n_links + 1)]


def cable_columns(n_segments):
    return [f"d{j}_{k}" for k in range(1, n_segments + 1) for j in range(1, 4)]


def _open(path, what):
    """The file as text (BOM stripped); standard input is read whole, to be read twice."""
    try:
        if path == STDIN:
            return io.StringIO(sys.stdin.buffer.read().decode("utf-8-sig"))
        f = open(path, newline="", encoding="utf-8-sig")
        f.read(1 << 16)  # a binary file fails here, not halfway through the numbers
        f.seek(0)
        return f
    except OSError as e:
        raise TrajectoryError(f"{path}: cannot read {what} ({e.strerror})") from None
    except UnicodeDecodeError:
        raise TrajectoryError(f"{path}: not a UTF-8 text file") from None


def _header(f, label):
    """(line number, column names, data line numbers): one pass over the lines."""
    header_line, header_text, lines = None, None, []
    try:
        for n, line in enumerate(f, start=1):
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            if header_line is None:
                header_line, header_text = n, line
            else:
                lines.append(n)
    except UnicodeDecodeError:
        raise TrajectoryError(f"{label}: not a UTF-8 text file") from None
    if header_line is None:
        raise TrajectoryError(f"{label}: no header row")
    try:
        header = [h.strip() for h in next(csv.reader([header_text]))]
    except csv.Error as e:
        raise TrajectoryError(f"{label}:{header_line}: the header is not CSV ({e})") from None
    if len(header) == 1:
        for sep, what in ((";", "semicolon"), ("\t", "tab")):
            if sep in header_text:
                raise TrajectoryError(f"{label}:{header_line}: the file is {what}-separated; usrt reads "
                                      f"comma-separated values (save it as CSV with commas)")
    return header_line, header, np.asarray(lines, dtype=np.int64)


def _check_header(header, header_line, label, n_links, n_segments):
    joints, cables = joint_columns(n_links), cable_columns(n_segments)
    allowed = {"t"} | set(joints) | {c + "_deg" for c in joints} | set(cables)
    seen = set()
    for h in header:
        if h not in allowed:
            shown = h if len(h) <= 40 else h[:40] + "..."
            raise TrajectoryError(
                f"{label}:{header_line}: unknown column '{shown}' (expected t, {joints[0]}..{joints[-1]} "
                f"[optionally _deg], or {cables[0]}..{cables[-1]})"
            )
        if h in seen:
            raise TrajectoryError(f"{label}:{header_line}: column '{h}' appears twice")
        seen.add(h)
    if "t" not in seen:
        raise TrajectoryError(f"{label}:{header_line}: no time column 't'")
    has_joint = [c for c in header if c.removesuffix("_deg") in joints]
    has_cable = [c for c in header if c in cables]
    if has_joint and has_cable:
        raise TrajectoryError(f"{label}:{header_line}: give joint angles or cable displacements, not both")
    if not has_joint and not has_cable:
        raise TrajectoryError(f"{label}:{header_line}: no joint-angle or cable-displacement columns")
    if has_joint:
        for name in joints:
            if name in seen and name + "_deg" in seen:
                raise TrajectoryError(f"{label}:{header_line}: both {name} and {name}_deg given")
            if name not in seen and name + "_deg" not in seen:
                raise TrajectoryError(f"{label}:{header_line}: missing joint column '{name}' (or '{name}_deg')")
    return bool(has_joint)


def _counted(lines, total, progress, every=20_000):
    for i, line in enumerate(lines, start=1):
        if progress is not None and i % every == 0:
            progress(i, total)
        yield line
    if progress is not None:
        progress(total, total)


def _first_bad_cell(f, header, lines, label):
    """Raise for the first row or cell NumPy refused (read cell by cell)."""
    wanted = set(int(n) for n in lines)
    for n, text in enumerate(f, start=1):
        if n not in wanted:
            continue
        cells = [c.strip() for c in text.rstrip("\r\n").split(",")]
        if len(cells) != len(header):
            raise TrajectoryError(f"{label}:{n}: {len(cells)} values for {len(header)} columns")
        for h, cell in zip(header, cells):
            shown = cell if len(cell) <= 40 else cell[:40] + "..."
            try:
                v = float(cell)
            except ValueError:
                raise TrajectoryError(f"{label}:{n}: {h} = '{shown}' is not a number") from None
            if not math.isfinite(v):
                raise TrajectoryError(f"{label}:{n}: {h} = '{shown}' is not finite")
    raise TrajectoryError(f"{label}: the numbers could not be read")


def read_columns(path, check_header, progress=None, what="trajectory"):
    """The numbers of a CSV input file (``"-"``: standard input) under the rules above --
    comma-separated, ``#`` comments, finite numbers, a time column ``t`` that increases:
    ``(label, header line, header, data lines, columns)``, the data lines the file line of
    each sample and columns a dict of float arrays. ``check_header(header, header_line,
    label)`` refuses the columns the file may not have; ``progress(done, total)`` follows
    the parsing.

    :raises TrajectoryError: naming the file, line, column and value of the first problem.
    """
    path = os.fspath(path)
    label = "<stdin>" if path == STDIN else os.path.basename(path)
    with _open(path, what) as f:
        header_line, header, lines = _header(f, label)
        check_header(header, header_line, label)
        if "t" not in header:
            raise TrajectoryError(f"{label}:{header_line}: no time column 't'")
        if not len(lines):
            raise TrajectoryError(f"{label}: header but no samples")
        f.seek(0)
        body = _counted((line for n, line in enumerate(f, start=1) if n > header_line and line.strip()
                         and not line.lstrip().startswith("#")), len(lines), progress)
        try:
            values = np.loadtxt(body, delimiter=",", ndmin=2, dtype=float)
            if values.shape != (len(lines), len(header)):
                raise ValueError("shape")
        except ValueError:
            f.seek(0)
            _first_bad_cell(f, header, lines, label)
        bad = ~np.isfinite(values)
        if bad.any():
            s, c = np.argwhere(bad)[0]
            f.seek(0)
            _first_bad_cell(f, header, lines[s:s + 1], label)
    columns = {h: values[:, i] for i, h in enumerate(header)}
    del values
    t = columns["t"] = np.ascontiguousarray(columns["t"])
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        i = bad[0] + 1
        raise TrajectoryError(f"{label}:{lines[i]}: t = {float(t[i])!r} does not increase "
                              f"(previous {float(t[i - 1])!r})")
    return label, header_line, header, lines, columns


def read_trajectory(path, n_links=6, n_segments=2, progress=None):
    """Read and validate a trajectory file (``"-"``: standard input); ``progress(done,
    total)`` is called as the samples are parsed.

    :raises TrajectoryError: naming the file, line, column and value of the first problem.
    """
    path = os.fspath(path)
    kind = {}

    def check(header, header_line, label):
        kind["joint"] = _check_header(header, header_line, label, n_links, n_segments)

    label, header_line, header, lines, columns = read_columns(path, check, progress)
    has_joint, t = kind["joint"], columns["t"]
    traj = TrajectoryFile(path=path, t=t, kind="q" if has_joint else "delta", lines=lines)
    joints = joint_columns(n_links)
    if has_joint:
        q = np.empty((len(t), 2 * n_links))
        for a, name in enumerate(joints):
            q[:, a] = columns[name] if name in columns else np.radians(columns[name + "_deg"])
        traj.q_des = q
    else:
        delta = np.zeros((len(t), 3, n_segments))
        prescribed = np.zeros((3, n_segments), dtype=bool)
        for k in range(n_segments):
            for j in range(3):
                name = f"d{j + 1}_{k + 1}"
                if name in columns:
                    delta[:, j, k] = columns[name]
                    prescribed[j, k] = True
            if prescribed[:, k].sum() not in (2, 3):
                raise TrajectoryError(
                    f"{label}:{header_line}: segment {k + 1} needs all three cable columns or the two "
                    f"tensioned ones, got {prescribed[:, k].sum()}"
                )
        if not prescribed.all() and any(prescribed[:, k].all() for k in range(n_segments)):
            raise TrajectoryError(
                f"{label}:{header_line}: give all six cable columns or two per segment, not a mix"
            )
        traj.delta_des, traj.prescribed = delta, prescribed
    return traj
