"""What the joint stops let a trajectory ask for: joint angles within the stops, and cable
displacements within the bound those stops imply (a file typed in millimetres asks for
metres of cable on a tail half a metre long, and is refused before any solve)."""

import numpy as np

# The stops are elastic (docs/model.md section 3): a loaded joint bends a little past beta_lim.
# The bound is taken at this multiple of the stop angle, well beyond any static or
# dynamic solution, still far below a unit mistake (a factor of 1000).
STOP_GIVE = 1.25
_DIRECTIONS = 72


def bend_angles(q, n_links):
    """Bend angle beta = arccos(cos phi cos theta) of each joint, (..., n_links)."""
    q = np.asarray(q, float)
    return np.arccos(np.clip(np.cos(q[..., :n_links]) * np.cos(q[..., n_links:]), -1.0, 1.0))


def first_row_beyond_stops(q_des, beta_lim):
    """Index of the first sample with a joint bent past beta_lim, with the joint (1-based)
    and its bend angle; None if every sample is within the stops."""
    n = q_des.shape[1] // 2
    beta = bend_angles(q_des, n)
    over = np.nonzero((beta > beta_lim + 1e-12).any(axis=1))[0]
    if not over.size:
        return None
    s = over[0]
    i = int(np.argmax(beta[s]))
    return s, i + 1, beta[s, i]


def displacement_bounds(tail, give=STOP_GIVE):
    """(3, n_segments): the largest |delta| (m) each cable can have with every joint bent
    at most ``give * beta_lim``, from the engine's cable displacements.

    A cable's displacement is the sum of its chords' changes, and each chord spans one
    joint: the bound adds, joint by joint, the largest change over that joint's bends
    (every direction, at the stop angle, where a chord is longest or shortest)."""
    p = tail.params
    n = p.n_links
    beta = give * p.beta_lim
    psi = np.linspace(0.0, 2 * np.pi, _DIRECTIONS, endpoint=False)
    # (phi, theta) with cos(phi) cos(theta) = cos(beta) along each direction psi
    phi = np.arctan(np.tan(beta) * np.cos(psi))
    theta = np.arcsin(np.clip(np.sin(beta) * np.sin(psi), -1.0, 1.0))
    bound = np.zeros((3, p.n_segments))
    for i in range(n):
        largest = np.zeros_like(bound)
        for a, b in zip(phi, theta):
            q = np.zeros(2 * n)
            q[i], q[n + i] = a, b
            largest = np.maximum(largest, np.abs(tail.cable_displacements(q)))
        bound += largest
    return bound


def first_displacement_beyond(delta_des, prescribed, bounds):
    """(sample, cable j, segment k, value, bound) of the first prescribed displacement
    beyond its bound (1-based cable and segment), or None."""
    over = (np.abs(delta_des) > bounds[None]) & prescribed[None]
    if not over.any():
        return None
    s, j, k = np.argwhere(over)[0]
    return int(s), int(j) + 1, int(k) + 1, float(delta_des[s, j, k]), float(bounds[j, k])
