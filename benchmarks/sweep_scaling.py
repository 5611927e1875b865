"""usrt-sweep's scaling: one 64-run design sweep (64 link masses, the horizontal spring
design for each, the dynamic model on a 5 s yaw sweep at 1 kHz) serially in this process
and on a LocalCluster of the machine's cores (or --workers), against each other in the
same run. The cluster's start-up (and its workers' first import of usrt) is timed apart
from the sweep; the ratio is serial time over the parallel sweep's. Also prints the
per-run cost (serial time / runs).

    python benchmarks/sweep_scaling.py [--runs 64] [--workers N] [--model dynamic|static]
"""

import argparse
import os
import tempfile
import time

import numpy as np

from usrt.design_sweep import load_design, sweep



def trajectory(path, seconds=5.0):
    """Every joint's yaw +-15 deg, one period over ``seconds``, at 1 kHz (0.5 s a run)."""
    t = np.arange(int(seconds * 1000) + 1) * 1e-3
    q = np.zeros((len(t), 12))
    q[:, 6:] = (np.radians(15.0) * np.cos(2 * np.pi * t / seconds))[:, None]
    header = "t," + ",".join(f"phi{i}" for i in range(1, 7)) + "," + ",".join(f"theta{i}" for i in range(1, 7))
    np.savetxt(path, np.column_stack([t, q]), delimiter=",", header=header, comments="", fmt="%.12g")


def warm():
    """What a run imports the first time (usrt's control layer, SciPy's optimisers), so that
    the parallel sweep is timed without it, as the serial one is after its first run."""
    import scipy.optimize  # noqa: F401

    import usrt.control  # noqa: F401
    import usrt.design_sweep.sweep  # noqa: F401


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=64)
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    ap.add_argument("--model", choices=("static", "dynamic"), default="dynamic")
    args = ap.parse_args()
    from dask.distributed import Client, LocalCluster

    masses = np.linspace(0.06, 0.09, args.runs)
    with tempfile.TemporaryDirectory() as tmp:
        trajectory(os.path.join(tmp, "yaw.csv"))
        warm()
        path = os.path.join(tmp, "design.toml")
        with open(path, "w") as f:
            f.write(f'model = "{args.model}"\ntrajectories = ["yaw.csv"]\n'
                    f"[parameters]\nmass = [{', '.join(repr(float(m)) for m in masses)}]\nsprings = \"horizontal\"\n")
        design = load_design(path)
        start = time.perf_counter()
        sweep(design, os.path.join(tmp, "serial"), workers=0)
        serial = time.perf_counter() - start
        start = time.perf_counter()
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None)
        with Client(cluster) as client:
            client.run(warm)
        startup = time.perf_counter() - start
        try:
            start = time.perf_counter()
            sweep(design, os.path.join(tmp, "dask"), scheduler=cluster.scheduler_address)
            parallel = time.perf_counter() - start
        finally:
            cluster.close()
        same = open(os.path.join(tmp, "serial", "results.csv")).read().count("\n") == \
            open(os.path.join(tmp, "dask", "results.csv")).read().count("\n")
    print(f"{args.runs} runs, horizontal springs and the {args.model} model on a 5 s yaw sweep, "
          f"{os.cpu_count()} cores")
    print(f"  serial (this process):        {serial:7.2f} s  ({serial / args.runs * 1e3:.0f} ms per run)")
    print(f"  LocalCluster, {args.workers} workers:      {parallel:7.2f} s  (+ {startup:.2f} s to start the cluster)")
    print(f"  speed-up: {serial / parallel:.2f}x ({serial / (parallel + startup):.2f}x with the start-up); "
          f"parallel efficiency {serial / parallel / args.workers:.0%}; tables {'alike' if same else 'DIFFER'}")


if __name__ == "__main__":
    main()
