"""The tail's geometry at one pose, as the viewer draws it, from
:meth:`usrt.Tail.kinematics` alone (docs/model.md section 2): no drawing library here.

Every point is the engine's: the spine runs d_0, o_1, d_1, ..., o_n, d_n; link i is drawn
from joint o_i to its disk d_i; cable j of segment k runs along its chords h_{i-1,j} ->
h_{i,j} for i = 1..tie_off[k] (segment 2 passes through the same holes as segment 1 on
the disks they share); the extension spring of subsegment i is a coil from its lower
anchor a_i to its upper anchor b_i.
"""

import numpy as np

DASHES = 5          # a slack cable's chord is drawn in this many dashes
DASH_DUTY = 0.55    # the drawn fraction of each dash period
COIL_TURNS = 7
COIL_RADIUS = 0.004  # m

# tension colours: pale yellow at no tension to dark red at the run's peak; slack is grey
TENSION_STOPS = np.array([[255, 214, 10], [247, 129, 0], [214, 39, 40], [110, 0, 40]], float)
SLACK_COLOUR = (150, 150, 150)
# a kinematic run has no tensions: each cable in its number's colour (as the figures)
CABLE_COLOURS = ((214, 39, 40), (255, 127, 14), (148, 103, 189))


class Pose:
    """The drawn geometry of one pose: ``kin`` is ``tail.kinematics(q)``, ``tie_off``
    the disks the segments end on."""

    def __init__(self, kin, tie_off):
        self.disks = np.asarray(kin["disks"], float)          # (n+1, 3), disk 0 the module
        self.rotations = np.asarray(kin["rotations"], float)  # (n+1, 3, 3)
        self.joints = np.asarray(kin["joints"], float)        # (n, 3)
        self.holes = np.asarray(kin["holes"], float)          # (n+1, 3, 3) [disk, cable, xyz]
        self.spring_lower = np.asarray(kin["spring_lower"], float)
        self.spring_upper = np.asarray(kin["spring_upper"], float)
        self.tie_off = [int(x) for x in tie_off]

    @property
    def n_links(self):
        return len(self.joints)

    @property
    def tip(self):
        return self.disks[-1]

    def spine(self):
        """(2 n + 1, 3): d_0, o_1, d_1, ..., o_n, d_n."""
        points = [self.disks[0]]
        for o, d in zip(self.joints, self.disks[1:]):
            points += [o, d]
        return np.array(points)

    def links(self):
        """(n, 2, 3): link i from its joint o_i to its disk d_i."""
        return np.stack([self.joints, self.disks[1:]], axis=1)

    def chords(self, segment, cable):
        """(tie_off[segment], 2, 3): the chords of cable ``cable`` (0-based) of segment
        ``segment`` (0-based), hole to hole from the module out."""
        end = self.tie_off[segment]
        return np.stack([self.holes[:end, cable], self.holes[1:end + 1, cable]], axis=1)

    def springs(self):
        """(n, 2, 3): each extension spring's anchors, lower (disk i-1) to upper (disk i)."""
        return np.stack([self.spring_lower, self.spring_upper], axis=1)


def segments(polyline):
    """(m - 1, 2, 3) line segments joining consecutive points of ``polyline`` (m, 3)."""
    p = np.asarray(polyline, float)
    return np.stack([p[:-1], p[1:]], axis=1)


def dashed(chords, dashes=DASHES, duty=DASH_DUTY):
    """Each chord of ``chords`` (m, 2, 3) as ``dashes`` dashes, the first starting at the
    chord's start and the last ending at its end: (m * dashes, 2, 3)."""
    chords = np.asarray(chords, float)
    period = 1.0 / (dashes - 1 + duty)
    starts = np.arange(dashes) * period
    s = np.stack([starts, starts + duty * period], axis=1)  # (dashes, 2) chord fractions
    a, b = chords[:, None, None, 0], chords[:, None, None, 1]
    return (a + s[None, :, :, None] * (b - a)).reshape(-1, 2, 3)


def coil(a, b, turns=COIL_TURNS, radius=COIL_RADIUS, points_per_turn=10):
    """A helical spring from ``a`` to ``b`` as line segments, straight for a tenth of the
    length at each end (so it starts at ``a`` and ends at ``b`` exactly)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    axis = b - a
    length = np.linalg.norm(axis)
    if length == 0.0:
        return np.stack([a, b])[None]
    u = axis / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    p1 = np.cross(u, helper)
    p1 /= np.linalg.norm(p1)
    p2 = np.cross(u, p1)
    s = np.linspace(0.0, 1.0, turns * points_per_turn + 1)
    angle = 2 * np.pi * turns * s
    ring = radius * np.sin(np.pi * s)[:, None] ** 0.25 * (np.outer(np.cos(angle), p1) + np.outer(np.sin(angle), p2))
    helix = a + np.outer(0.1 + 0.8 * s, axis) + ring
    return segments(np.vstack([a, helix, b]))


def tension_colour(T, peak):
    """RGB (0..255 ints) of a tension ``T`` (N) on the scale 0..``peak``."""
    x = 0.0 if not peak > 0 else float(np.clip(T / peak, 0.0, 1.0))
    pos = x * (len(TENSION_STOPS) - 1)
    i = min(int(pos), len(TENSION_STOPS) - 2)
    c = TENSION_STOPS[i] + (pos - i) * (TENSION_STOPS[i + 1] - TENSION_STOPS[i])
    return tuple(int(round(v)) for v in c)


def tension_gradient_css():
    """The tension scale as a CSS linear gradient (for the legend)."""
    stops = ", ".join(f"rgb({int(r)},{int(g)},{int(b)})" for r, g, b in TENSION_STOPS)
    return f"linear-gradient(to right, {stops})"
