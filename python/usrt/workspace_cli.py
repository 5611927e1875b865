"""``usrt-workspace``: sample the tip points a tail's static model reaches with every joint
within its stop (docs/model.md section 9), and draw them, print them or write them.

Exit status: 0 on success, 2 for bad input (nothing is written), 1 when the sampling
found no point, 141 when standard output was closed (``| head``).
"""

import argparse
import json
import math
import os
import sys

from usrt import __version__
from usrt._core import BasePose
from usrt.closed_pipe import run_to_closed_pipe
from usrt.errors import InputError
from usrt.run_trajectory import SPRING_CHOICES, parameters
from usrt.springs_cli import check_plot_path
from usrt.tail import Tail
from usrt.workspace import DEFAULT_POINTS, DEFAULT_POINTS_PER_RAY, workspace

PROG = "usrt-workspace"


def build_parser():
    p = argparse.ArgumentParser(
        prog=PROG,
        description="The reachable tip points of a USRT's static model, over the cable displacements up to the "
        "joint stops, with the boundary where a joint reaches its stop.",
    )
    p.add_argument("--version", action="version", version=f"{PROG} (usrt) {__version__}")
    p.add_argument("-n", "--points", type=int, default=DEFAULT_POINTS,
                   help=f"about this many tip points (default {DEFAULT_POINTS})")
    p.add_argument("--points-per-ray", type=int, default=DEFAULT_POINTS_PER_RAY,
                   help=f"static shapes along each ray of displacements, the last at a stop "
                   f"(default {DEFAULT_POINTS_PER_RAY})")
    p.add_argument("--params", metavar="FILE.toml", help="override any usrt.Parameters field")
    p.add_argument("--springs", choices=SPRING_CHOICES, help="extension springs k_ex, as usrt-run's --springs")
    p.add_argument("--base-rpy", nargs=3, type=float, metavar=("ROLL", "PITCH", "YAW"),
                   help="a still base tilted by the robot's roll, pitch, yaw (degrees; usrt.BasePose's convention): "
                   "the statics see its gravity direction, and the points are in the base frame")
    p.add_argument("--plot", metavar="OUT.png", help="the points in three views, with the straight tail and a few "
                   "shapes at their stops drawn in")
    p.add_argument("--csv", metavar="POINTS.csv", help="every point: tip, boundary, stop joint, ray, the cable "
                   "displacements, tensions and taut cables")
    p.add_argument("--json", action="store_true", help="print the summary as JSON (else as text)")
    return p


def check_file_path(path, option):
    """:raises InputError: for an output file that could not be written."""
    if path is None:
        return
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise InputError(f"{option} {path}: is a folder; name a file")
    if not os.path.isdir(folder):
        raise InputError(f"{option} {path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise InputError(f"{option} {path}: cannot write in {folder}")


def text(summary):
    lo, hi = summary["tip_min_m"], summary["tip_max_m"]
    box = ", ".join(f"{x} {a:.3f}..{b:.3f}" for x, a, b in zip("xyz", lo, hi))
    return (f"{summary['points']} reachable tip points over {summary['rays']} rays, {summary['boundary_points']} on "
            f"the boundary (a joint at its stop); tip {box} m; distance from joint 1 "
            f"{summary['reach_m']['min']:.3f}..{summary['reach_m']['max']:.3f} m")


def main(argv=None):
    args = build_parser().parse_args(argv)
    return run_to_closed_pipe(_main, args)


def _main(args):
    try:
        for name in ("points", "points_per_ray"):
            if getattr(args, name) < 1:
                raise InputError(f"--{name.replace('_', '-')} {getattr(args, name)}: expected a whole number >= 1")
        params = parameters(args.params, args.springs)
        base = None
        if args.base_rpy is not None:
            if not all(math.isfinite(a) for a in args.base_rpy):
                raise InputError(f"--base-rpy {' '.join(map(str, args.base_rpy))}: expected three finite angles")
            base = BasePose(rpy=[math.radians(a) for a in args.base_rpy])
        check_plot_path(args.plot)
        check_file_path(args.csv, "--csv")
        if args.plot:
            from usrt import plots

            plots.require_matplotlib("--plot")
    except (InputError, ValueError) as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    ws = workspace(Tail(params), args.points, args.points_per_ray, base=base)
    if not len(ws):
        print(f"{PROG}: no static shape within the stops was found (not even the unloaded one)", file=sys.stderr)
        return 1
    summary = ws.summary()
    if args.csv:
        ws.write_csv(args.csv)
    if args.plot:
        from usrt import plots

        plots.workspace(args.plot, ws, f"workspace: {len(ws)} reachable tip points, boundary where a joint reaches "
                        f"its stop" + ("" if base is None else f" (base frame, base tilted by roll, pitch, yaw "
                        f"{', '.join(f'{a:g}' for a in args.base_rpy)} deg)"))
    print(json.dumps(summary, indent=2) if args.json else text(summary))
    return 0
