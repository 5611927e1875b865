"""Reading floating-body files for ``usrt-run --body`` (docs/model.md section 8): the rigid
body that carries the tail in flight, and its pose and twist at the trajectory's first time.

    mass = 4.0                              # kg
    inertia = [0.0173, 0.0581, 0.0453]      # kg m^2 about the body's COM, base axes:
                                            #   the diagonal, or the 3 x 3 matrix
    com = [0.0, 0.0, -0.25]                 # m, the COM from o_1 in base axes (default 0)

    [initial]                               # all optional: at rest, level, at the origin
    rpy = [0.785, 0.0, 0.0]                 # rad (or rpy_deg, or orientation = [w, x, y, z])
    position = [0.0, 0.0, 0.0]              # m, o_1 in the world (x up)
    velocity = [0.0, 0.0, 0.0]              # m/s, of o_1, world axes
    angular_velocity = [0.0, 0.0, 0.0]      # rad/s, base axes

Roll, pitch and yaw are the base file's (:mod:`usrt.base_file`). Unknown keys, a missing
mass, an inertia that is not symmetric positive definite (or breaks a rigid body's
triangle inequality), a quaternion that is not unit: :class:`BodyFileError` naming the
file and the key.
"""

import difflib

import numpy as np

from usrt import _core
from usrt.errors import InputError
from usrt.toml_file import load_toml

BODY_KEYS = ("mass", "inertia", "com", "initial")
INITIAL_KEYS = ("position", "orientation", "rpy", "rpy_deg", "velocity", "angular_velocity")
UNIT_TOLERANCE = 1e-6


class BodyFileError(InputError):
    """A floating-body file is malformed: the message names the file and the key."""


def _unknown(path, keys, allowed, where):
    for key in keys:
        if key not in allowed:
            close = difflib.get_close_matches(key, allowed, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise BodyFileError(f"{path}: unknown key '{where}{key}' (expected {', '.join(allowed)}){hint}")


def _shape(value):
    """The array shape of nested lists of numbers (TOML's ints and floats, not booleans);
    None for anything else."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return ()
    if isinstance(value, list) and value:
        shapes = {_shape(v) for v in value}
        if len(shapes) == 1 and None not in shapes:
            return (len(value),) + shapes.pop()
    return None


def _numbers(path, name, value, shape):
    """``value`` as a finite float array of ``shape``; BodyFileError naming ``name``."""
    if _shape(value) != shape:
        what = "a number" if shape == () else f"{shape[0]} numbers" if len(shape) == 1 else "a 3 x 3 array of numbers"
        raise BodyFileError(f"{path}: {name}: expected {what}, got {value!r}")
    a = np.array(value, dtype=float)
    if not np.isfinite(a).all():
        raise BodyFileError(f"{path}: {name} = {value!r} is not finite")
    return a


def _inertia(path, value):
    if _shape(value) == (3,):
        diagonal = _numbers(path, "inertia", value, (3,))
        if not (diagonal > 0).all():
            raise BodyFileError(f"{path}: inertia: the principal moments {value!r} must all be > 0 (kg m^2)")
        return np.diag(diagonal)
    if _shape(value) != (3, 3):
        raise BodyFileError(f"{path}: inertia: expected the 3 principal moments or a 3 x 3 array of numbers, "
                            f"got {value!r}")
    I = _numbers(path, "inertia", value, (3, 3))
    scale = np.abs(I).max()
    if np.abs(I - I.T).max() > 1e-12 * scale:
        raise BodyFileError(f"{path}: inertia: not symmetric ({I.tolist()})")
    e = np.linalg.eigvalsh(I)
    if not e[0] > 0:
        raise BodyFileError(f"{path}: inertia: not positive definite (eigenvalues {', '.join(f'{x:.6g}' for x in e)} "
                            "kg m^2; the inertia about the body's centre of mass)")
    return I


def _initial(path, table):
    if not isinstance(table, dict):
        raise BodyFileError(f"{path}: initial: expected a table ([initial]), got {table!r}")
    _unknown(path, table, INITIAL_KEYS, "initial.")
    given = [k for k in ("orientation", "rpy", "rpy_deg") if k in table]
    if len(given) > 1:
        raise BodyFileError(f"{path}: initial: give one of orientation, rpy, rpy_deg, not {' and '.join(given)}")
    state = {k: _numbers(path, "initial." + k, table[k], (3,))
             for k in ("position", "velocity", "angular_velocity") if k in table}
    if "orientation" in table:
        q = _numbers(path, "initial.orientation", table["orientation"], (4,))
        norm = float(np.linalg.norm(q))
        if abs(norm - 1.0) > UNIT_TOLERANCE:
            raise BodyFileError(f"{path}: initial.orientation = {table['orientation']!r} has |q| = {norm:.9g}, not a "
                                "unit quaternion (w, x, y, z)")
        state["orientation"] = q
    elif "rpy" in table:
        state["rpy"] = _numbers(path, "initial.rpy", table["rpy"], (3,))
    elif "rpy_deg" in table:
        state["rpy"] = np.radians(_numbers(path, "initial.rpy_deg", table["rpy_deg"], (3,)))
    return _core.BodyState(**state)


def read_body(path):
    """``(usrt.Body, usrt.BodyState)`` of a floating-body file.

    :raises BodyFileError: naming the file and the key of the first problem."""
    data = load_toml(path, "body file", BodyFileError)
    _unknown(path, data, BODY_KEYS, "")
    for key in ("mass", "inertia"):
        if key not in data:
            raise BodyFileError(f"{path}: missing '{key}' ({'kg' if key == 'mass' else 'kg m^2 about the COM'})")
    mass = float(_numbers(path, "mass", data["mass"], ()))
    if not mass > 0:
        raise BodyFileError(f"{path}: mass = {data['mass']!r}: must be > 0 (kg)")
    inertia = _inertia(path, data["inertia"])
    com = _numbers(path, "com", data["com"], (3,)) if "com" in data else np.zeros(3)
    try:
        body = _core.Body(mass, inertia, com=com)
    except ValueError as e:  # the engine's word: the triangle inequality of the principal moments
        raise BodyFileError(f"{path}: {str(e).replace('Body.', '')}") from None
    return body, _initial(path, data.get("initial", {}))
