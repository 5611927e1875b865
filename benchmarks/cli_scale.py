"""usrt-run at scale: a 200 000-row joint-angle trajectory (a slow yaw sweep at 1 kHz)
through the static and the dynamic model, wall time and peak memory of the whole command,
against baselines measured in the same run:

* time: the engine's own solve of the same samples (``tail.static_trajectory`` on the
  displacements, or ``tail.simulate``) in this process -- the ratio is what reading,
  checking, writing and the rest of usrt-run cost on top;
* memory: the peak resident size of ``python -c "import usrt"`` plus the bytes of the
  arrays the run holds (every array of the Solution and of its setpoints, counted on the
  Solution ``usrt.run`` returns in this process) -- the ratio is how far above "the arrays
  and the interpreter" the command peaks.

    python benchmarks/cli_scale.py [--rows 200000] [--model static|dynamic|both]
"""

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

import usrt


def trajectory(path, rows):
    """A yaw sweep of every joint, +-15 deg, over rows ms (motor speeds well in limits)."""
    t = np.arange(rows) * 1e-3
    theta = np.radians(15.0) * np.cos(2 * np.pi * t / max(t[-1], 1e-3))
    q = np.zeros((rows, 12))
    q[:, 6:] = theta[:, None]
    header = "t," + ",".join(f"phi{i}" for i in range(1, 7)) + "," + ",".join(f"theta{i}" for i in range(1, 7))
    np.savetxt(path, np.column_stack([t, q]), delimiter=",", header=header, comments="", fmt="%.12g")
    return t, q


def child_run(args):
    """(wall s, peak RSS MiB) of one command in a fresh process."""
    code = ("import resource, subprocess, sys, time; t = time.perf_counter(); "
            f"r = subprocess.run({args!r}, stdout=subprocess.DEVNULL); w = time.perf_counter() - t; "
            "print(w, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024, r.returncode)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    wall, rss, rc = float(out[0]), float(out[1]), int(out[2])
    if rc not in (0, 1):
        raise RuntimeError(f"{args}: exit {rc}")
    return wall, rss


def array_bytes(path, model):
    """MiB of every array a Solution of ``path`` and its setpoints hold (an object array
    counted by its references: its strings are shared)."""
    solution = usrt.run(path, model=model)
    arrays = [v for v in vars(solution).values() if isinstance(v, np.ndarray)]
    sp = solution.setpoints()
    if sp is not None:
        arrays += [sp.t, sp.position, sp.velocity, sp.torque]
    return sum(a.nbytes for a in arrays) / 2**20


def engine_time(model, t, q):
    tail = usrt.Tail()
    started = time.perf_counter()
    if model == "static":
        delta = np.array([tail.cable_displacements(x) for x in q])
        tail.static_trajectory(delta)
    else:
        tail.simulate(usrt.Trajectory(t, q_des=q), t)
    return time.perf_counter() - started


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rows", type=int, default=200_000)
    p.add_argument("--model", choices=("static", "dynamic", "both"), default="both")
    args = p.parse_args()
    models = ("static", "dynamic") if args.model == "both" else (args.model,)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "long.csv")
        t, q = trajectory(path, args.rows)
        size = os.path.getsize(path) / 2**20
        _, import_rss = child_run([sys.executable, "-c", "import usrt"])
        print(f"{args.rows} rows, {size:.1f} MiB of CSV; python -c 'import usrt' peaks at {import_rss:.0f} MiB")
        for model in models:
            out = os.path.join(tmp, "out-" + model)
            wall, rss = child_run([sys.executable, "-m", "usrt", "--trajectory", path, "--model", model,
                                   "--out", out, "--quiet"])
            solve = engine_time(model, t, q)
            arrays = array_bytes(path, model)
            written = sum(os.path.getsize(os.path.join(out, f)) for f in os.listdir(out)) / 2**20
            print(f"{model:>8}: usrt-run {wall:.2f} s, engine solve alone {solve:.2f} s (ratio {wall / solve:.2f}); "
                  f"peak {rss:.0f} MiB against {import_rss:.0f} MiB + {arrays:.0f} MiB of arrays "
                  f"(ratio {rss / (import_rss + arrays):.2f}; above the interpreter {rss - import_rss:.0f} MiB, "
                  f"{(rss - import_rss) / arrays:.2f} times the arrays); wrote {written:.1f} MiB")


if __name__ == "__main__":
    main()
