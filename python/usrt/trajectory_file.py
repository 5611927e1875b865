"""Reading trajectory CSV files for ``usrt-run``.

A file has a header row, then one row per sample; lines starting with ``#`` are
comments. Column ``t`` (s, finite, strictly increasing) and either

* the desired joint angles ``phi1..phiN, theta1..thetaN`` (rad; ``phi1_deg`` etc. in
  degrees), or
* prescribed cable displacements ``d{j}_{k}`` (m, cable j of segment k): all of them,
  or exactly two per segment (those two are then the tensioned pair).

Any other column is an error. Errors are :class:`usrt.errors.TrajectoryError` with the
file, line, column and value.
"""

import csv
import math
import os
from dataclasses import dataclass, field

import numpy as np

from usrt.errors import TrajectoryError


@dataclass
class Trajectory:
    """A sampled trajectory: ``t`` (steps,), and ``q_des`` (steps, nq) or ``delta_des``
    (steps, 3, n_segments) with ``prescribed`` (3, n_segments) saying which cables."""

    path: str
    t: np.ndarray
    kind: str  # "q" or "delta"
    q_des: np.ndarray = None
    delta_des: np.ndarray = None
    prescribed: np.ndarray = None
    lines: list = field(default_factory=list)  # file line of each sample

    @property
    def name(self):
        return os.path.splitext(os.path.basename(self.path))[0]

    def taut(self):
        """The tensioned pair of each segment (e.g. ((2, 3), (1, 2))) when only four cables
        are prescribed, else None."""
        if self.kind != "delta" or self.prescribed.all():
            return None
        return tuple(tuple(int(j) + 1 for j in np.nonzero(col)[0]) for col in self.prescribed.T)


def joint_columns(n_links):
    return [f"phi{i}" for i in range(1, n_links + 1)] + [f"theta{i}" for i in range(1, n_links + 1)]


def cable_columns(n_segments):
    return [f"d{j}_{k}" for k in range(1, n_segments + 1) for j in range(1, 4)]


def read_trajectory(path, n_links=6, n_segments=2):
    """Read and validate a trajectory file.

    :raises TrajectoryError: naming the file, line, column and value of the first problem.
    """
    label = os.path.basename(path)
    try:
        with open(path, newline="") as f:
            raw = list(enumerate(f, start=1))
    except OSError as e:
        raise TrajectoryError(f"{path}: cannot read trajectory ({e.strerror})") from None
    except UnicodeDecodeError:
        raise TrajectoryError(f"{path}: not a text file") from None

    rows = [(n, line) for n, line in raw if line.strip() and not line.lstrip().startswith("#")]
    if not rows:
        raise TrajectoryError(f"{label}: no header row")
    header_line, header_text = rows[0]
    header = [h.strip() for h in next(csv.reader([header_text]))]
    joints, cables = joint_columns(n_links), cable_columns(n_segments)
    allowed = {"t"} | set(joints) | {c + "_deg" for c in joints} | set(cables)
    seen = set()
    for h in header:
        if h not in allowed:
            raise TrajectoryError(
                f"{label}:{header_line}: unknown column '{h}' (expected t, {joints[0]}..{joints[-1]} "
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

    values = {h: [] for h in header}
    lines = []
    for n, text in rows[1:]:
        cells = [c.strip() for c in next(csv.reader([text]))]
        if len(cells) != len(header):
            raise TrajectoryError(f"{label}:{n}: {len(cells)} values for {len(header)} columns")
        for h, cell in zip(header, cells):
            try:
                v = float(cell)
            except ValueError:
                raise TrajectoryError(f"{label}:{n}: {h} = '{cell}' is not a number") from None
            if not math.isfinite(v):
                raise TrajectoryError(f"{label}:{n}: {h} = '{cell}' is not finite")
            values[h].append(v)
        lines.append(n)
    if not lines:
        raise TrajectoryError(f"{label}: header but no samples")

    t = np.asarray(values["t"])
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        i = bad[0] + 1
        raise TrajectoryError(f"{label}:{lines[i]}: t = {float(t[i])!r} does not increase "
                              f"(previous {float(t[i - 1])!r})")

    traj = Trajectory(path=path, t=t, kind="q" if has_joint else "delta", lines=lines)
    if has_joint:
        q = np.empty((len(t), 2 * n_links))
        for a, name in enumerate(joints):
            q[:, a] = values[name] if name in values else np.radians(values[name + "_deg"])
        traj.q_des = q
    else:
        delta = np.zeros((len(t), 3, n_segments))
        prescribed = np.zeros((3, n_segments), dtype=bool)
        for k in range(n_segments):
            for j in range(3):
                name = f"d{j + 1}_{k + 1}"
                if name in values:
                    delta[:, j, k] = values[name]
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


def first_row_beyond_stops(traj, beta_lim):
    """Index of the first q_des sample with a joint bent past beta_lim, with the joint
    (1-based) and its bend angle; None if every sample is within the stops."""
    n = traj.q_des.shape[1] // 2
    phi, theta = traj.q_des[:, :n], traj.q_des[:, n:]
    beta = np.arccos(np.clip(np.cos(phi) * np.cos(theta), -1.0, 1.0))
    over = np.nonzero((beta > beta_lim + 1e-12).any(axis=1))[0]
    if not over.size:
        return None
    s = over[0]
    i = int(np.argmax(beta[s]))
    return s, i + 1, beta[s, i]
