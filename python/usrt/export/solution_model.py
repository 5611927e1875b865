"""``usrt-run --export-mjcf``: the model beside a solution, with a keyframe per snapshot
time holding the solved shape and the servo controls that keep it there."""

import numpy as np

from usrt.atomic_files import atomic_open
from usrt.export.actuators import cable_servos, hold_controls
from usrt.export.mjcf import Keyframe, mjcf


def solution_keyframes(params, servos, slack_margin, t, q, delta, T, taut, instants):
    """A Keyframe per instant, at the nearest solved sample (rows with NaN are skipped;
    instants sharing a sample share its keyframe). Where the taut cables are unknown (the
    kinematic model) every cable holds its length."""
    solved = np.nonzero(np.isfinite(q).all(axis=1) & np.isfinite(delta).reshape(len(t), -1).all(axis=1))[0]
    keys, used = [], set()
    for instant in instants:
        if not len(solved):
            break
        s = solved[np.argmin(np.abs(t[solved] - instant))]
        if s in used:
            continue
        used.add(s)
        tension = np.nan_to_num(T[s])
        # unknown (None): all three taut, with no tension
        sets = taut[s] if taut[s] is not None else ((1, 2, 3),) * delta[s].shape[1]
        ctrl = hold_controls(params, servos, delta[s], tension, sets, slack_margin)
        keys.append(Keyframe(name=f"t={t[s]:.9g}s", time=float(t[s]), q=q[s], ctrl=ctrl))
    return keys


def write_solution_model(path, params, module, t, q, delta, T, taut, instants=None):
    """Write the tail's MJCF (prefix tail_, position servos of ``module``) to ``path`` with
    a keyframe per instant (default: start, middle, end). Returns the path."""
    t = np.asarray(t, float)
    if instants is None:
        instants = [t[0], t[0] + 0.5 * (t[-1] - t[0]), t[-1]]
    servos = cable_servos(params, module)
    keys = solution_keyframes(params, servos, module.slack_margin, t, np.asarray(q), np.asarray(delta),
                              np.asarray(T), list(taut), instants)
    text = mjcf(params, "tail_", "position", module, keyframes=keys)
    with atomic_open(path) as f:
        f.write(text)
    return path
