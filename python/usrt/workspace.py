"""The workspace (docs/model.md section 9): the tip points the static model reaches with
every joint within its stop, sampled over the cable displacements by the engine
(:meth:`usrt._core.Tail.workspace_samples`). Each ray of displacements ends where a joint
of the static shape reaches its stop: those points are the boundary."""

import math

import numpy as np

from usrt import _core, taut_sets
from usrt.atomic_files import atomic_open
from usrt.csv_table import DEFAULT_DIGITS, write_table
from usrt.errors import InputError
from usrt.trajectory_file import cable_columns

DEFAULT_POINTS = 2000
DEFAULT_POINTS_PER_RAY = 8


class Workspace:
    """Sampled static shapes: ``tip`` (N, 3) m in the base frame, ``q`` (N, nq) rad,
    ``T`` and ``delta`` (N, 3, n_segments) N and m (the commanded displacements), ``taut``
    (N, n_segments, 3) bool, ``stop`` (N,) the joint at its stop on a boundary point (0
    inside), ``ray`` (N,) the ray (-1: the unloaded shape, first). ``base``: the still
    base pose they were solved on (a BasePose; None: level, at the origin)."""

    def __init__(self, params, samples, rays, points_per_ray, base=None):
        self.params, self.rays, self.points_per_ray, self.base = params, rays, points_per_ray, base
        self.tip = np.asarray(samples["tip"], float)
        self.q = np.asarray(samples["q"], float)
        self.T = np.asarray(samples["T"], float)
        self.delta = np.asarray(samples["delta"], float)
        self.taut = taut_sets.from_engine(samples["taut"], params.n_segments)
        self.stop = np.asarray(samples["stop"], int)
        self.ray = np.asarray(samples["ray"], int)

    def __len__(self):
        return len(self.tip)

    def __repr__(self):
        return (f"usrt.Workspace({len(self)} tip points, {int(self.boundary.sum())} on the boundary, "
                f"{self.rays} rays)")

    @property
    def tip_world(self):
        """(N, 3) m: the tips in the world, position + R_b tip (the tips themselves on a level
        base at the origin)."""
        if self.base is None:
            return self.tip.copy()
        return self.base.position + self.tip @ np.asarray(self.base.rotation).T

    @property
    def boundary(self):
        """(N,) bool: the points with a joint at its stop."""
        return self.stop > 0

    def summary(self):
        """What usrt-workspace --json prints: counts, the bounding box, the reach."""
        reach = np.linalg.norm(self.tip, axis=1)
        rays_with_boundary = len(set(self.ray[self.boundary].tolist()))
        return {
            "points": len(self),
            "boundary_points": int(self.boundary.sum()),
            "rays": self.rays,
            "points_per_ray": self.points_per_ray,
            "rays_without_boundary": self.rays - rays_with_boundary,
            "tip_min_m": self.tip.min(axis=0).tolist(),
            "tip_max_m": self.tip.max(axis=0).tolist(),
            "reach_m": {"min": float(reach.min()), "max": float(reach.max())},
            "unloaded_tip_m": self.tip[0].tolist() if len(self) and self.ray[0] == -1 else None,
            "beta_lim_rad": self.params.beta_lim,
            "base_rpy_deg": None if self.base is None else np.degrees(self.base.rpy).tolist(),
        }

    def columns(self):
        """(header, units, columns) of the points' CSV file."""
        S = self.params.n_segments
        header = ["tip_x", "tip_y", "tip_z", "boundary", "stop_joint", "ray"]
        units = ["m", "m", "m", "-", "-", "-"]
        cols = list(self.tip.T) + [self.boundary.astype(float), self.stop.astype(float), self.ray.astype(float)]
        header += cable_columns(S)
        units += ["m"] * 3 * S
        cols += [self.delta[:, j, k] for k in range(S) for j in range(3)]
        header += [f"T{j}_{k}" for k in range(1, S + 1) for j in range(1, 4)]
        units += ["N"] * 3 * S
        cols += [self.T[:, j, k] for k in range(S) for j in range(3)]
        text = taut_sets.to_text(self.taut, np.ones(len(self), bool))
        header += [f"pair_{k}" for k in range(1, S + 1)]
        units += ["cables"] * S
        cols += [text[:, k] for k in range(S)]
        return header, units, cols

    def write_csv(self, path, digits=DEFAULT_DIGITS):
        header, units, cols = self.columns()
        with atomic_open(path) as f:
            write_table(f, header, units, cols, digits, integer=["boundary", "stop_joint", "ray"],
                        comments=[f"usrt workspace: {len(self)} static shapes over {self.rays} rays of cable "
                                  f"displacements, each to a joint at its stop (boundary 1)"])
        return path


def still_pose(base):
    """The BasePose of a still base: a BasePose, a still BaseMotion, or None (level).

    :raises ValueError: a BaseMotion that moves; TypeError: anything else."""
    if base is None or isinstance(base, _core.BasePose):
        return base
    if isinstance(base, _core.BaseMotion):
        if not base.is_still:
            raise ValueError("base: this BaseMotion moves (it rotates or accelerates); the workspace is static and "
                             "takes a still base (BaseMotion.still)")
        return base.at(base.t_begin if math.isfinite(base.t_begin) else 0.0)
    raise TypeError("base: expected a usrt.BasePose or a still usrt.BaseMotion")


def workspace(tail, n=DEFAULT_POINTS, points_per_ray=DEFAULT_POINTS_PER_RAY, base=None):
    """About ``n`` reachable tip points of ``tail``'s static model: ceil((n - 1) /
    points_per_ray) rays of displacements, points_per_ray shapes along each, the last
    with a joint at its stop; the unloaded shape first. ``base``: a still, tilted base
    (BasePose or BaseMotion.still; None: level): the statics see its gravity direction,
    the tips are in its frame (``Workspace.tip_world`` in the world's).

    :raises InputError: n or points_per_ray not a whole number >= 1."""
    for name, v in (("n", n), ("points_per_ray", points_per_ray)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise InputError(f"{name} {v!r}: expected a whole number >= 1")
    pose = still_pose(base)
    rays = max(1, math.ceil((n - 1) / points_per_ray))
    return Workspace(tail.params, tail.workspace_samples(rays, points_per_ray, base=pose), rays, points_per_ray,
                     base=pose)
