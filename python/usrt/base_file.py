"""Reading base-motion CSV files for ``usrt-run --base`` (docs/model.md section 8): the pose
of the tail's base frame over time, under the trajectory files' rules
(:func:`usrt.trajectory_file.read_columns`: comma-separated, ``#`` comments, finite numbers,
``t`` in s increasing). The columns are ``t``, the position of o_1 in the world
``base_x, base_y, base_z`` (m; the world is the base frame at rest: x up) and the
orientation R_b (world <- base), either as unit quaternions ``base_qw, base_qx, base_qy,
base_qz`` -- sign-continuous, each within 90 degrees of the one before -- or as the robot's
``base_roll, base_pitch, base_yaw`` (rad; about the tail's axis z, the lateral axis y and
the up axis x, R_b = Rx(yaw) Ry(pitch) Rz(roll)). Errors are
:class:`usrt.errors.TrajectoryError` naming the file, line and columns.
"""

import re

import numpy as np

from usrt import _core
from usrt.errors import TrajectoryError
from usrt.trajectory_file import read_columns

POSITION = ("base_x", "base_y", "base_z")
QUATERNION = ("base_qw", "base_qx", "base_qy", "base_qz")
RPY = ("base_roll", "base_pitch", "base_yaw")
UNIT_TOLERANCE = 1e-6
MAX_TURN_DEG = 90.0


def _check_header(header, header_line, label):
    allowed = {"t", *POSITION, *QUATERNION, *RPY}
    for h in header:
        if h not in allowed:
            shown = h if len(h) <= 40 else h[:40] + "..."
            raise TrajectoryError(f"{label}:{header_line}: unknown column '{shown}' in a base motion (expected t, "
                                  f"{', '.join(POSITION)} and {'..'.join(QUATERNION[::3])} or {', '.join(RPY)})")
    if len(set(header)) != len(header):
        twice = next(h for h in header if header.count(h) > 1)
        raise TrajectoryError(f"{label}:{header_line}: column '{twice}' appears twice")
    for group, what in ((POSITION, "position"),):
        missing = [c for c in group if c not in header]
        if missing:
            raise TrajectoryError(f"{label}:{header_line}: missing {what} column '{missing[0]}'")
    has_q, has_rpy = any(c in header for c in QUATERNION), any(c in header for c in RPY)
    if has_q and has_rpy:
        raise TrajectoryError(f"{label}:{header_line}: give the orientation as quaternions or as roll, pitch, yaw, "
                              "not both")
    if not has_q and not has_rpy:
        raise TrajectoryError(f"{label}:{header_line}: no orientation columns ({', '.join(QUATERNION)} or "
                              f"{', '.join(RPY)})")
    group = QUATERNION if has_q else RPY
    missing = [c for c in group if c not in header]
    if missing:
        raise TrajectoryError(f"{label}:{header_line}: missing orientation column '{missing[0]}'")


def _check_quaternions(q, lines, label):
    norm = np.linalg.norm(q, axis=1)
    bad = np.nonzero(np.abs(norm - 1.0) > UNIT_TOLERANCE)[0]
    if bad.size:
        s = bad[0]
        raise TrajectoryError(f"{label}:{lines[s]}: base_qw..base_qz = ({', '.join(f'{x:g}' for x in q[s])}) has "
                              f"|q| = {norm[s]:.9g}, not a unit quaternion")
    dots = np.einsum("ij,ij->i", q[1:], q[:-1])
    flipped = np.nonzero(dots < 0)[0]
    if flipped.size:
        s = flipped[0] + 1
        raise TrajectoryError(f"{label}:{lines[s]}: base_qw..base_qz flips sign from line {lines[s - 1]} (q and -q "
                              f"are the same rotation; give a sign-continuous stream, each q . q_before > 0)")
    turns = np.degrees(2 * np.arccos(np.clip(dots, -1.0, 1.0)))
    far = np.nonzero(turns > MAX_TURN_DEG)[0]
    if far.size:
        s = far[0] + 1
        raise TrajectoryError(f"{label}:{lines[s]}: base_qw..base_qz turns {turns[s - 1]:.1f} deg from line "
                              f"{lines[s - 1]}: at most {MAX_TURN_DEG:g} deg between samples (sample the motion finer)")


def read_base(path, progress=None):
    """``(usrt.BaseMotion, lines)`` of a base-motion file (``"-"``: standard input), lines the
    file line of each sample.

    :raises TrajectoryError: naming the file, line and columns of the first problem.
    """
    label, _, header, lines, columns = read_columns(path, _check_header, progress, what="base motion")
    t = columns["t"]
    if len(t) < 2:
        raise TrajectoryError(f"{label}: one sample; a base motion needs two or more (a still base: the same pose "
                              "on two lines)")
    position = np.column_stack([columns[c] for c in POSITION])
    if QUATERNION[0] in columns:
        orientation = {"orientation": np.column_stack([columns[c] for c in QUATERNION])}
        _check_quaternions(orientation["orientation"], lines, label)
    else:
        orientation = {"rpy": np.column_stack([columns[c] for c in RPY])}
    try:
        motion = _core.BaseMotion(t, position=position, **orientation)
    except ValueError as e:  # the engine's word on a sample (the turn between two rpy samples)
        found = re.match(r"orientation\[(\d+)\]:? ?(.*)", str(e))
        if found is None:
            raise TrajectoryError(f"{label}: {e}") from None
        raise TrajectoryError(f"{label}:{lines[int(found.group(1))]}: the orientation {found.group(2)}") from None
    return motion, lines
