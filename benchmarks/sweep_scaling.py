"""usrt-sweep's scaling: one 64-run design sweep (the dynamic model on the 0.5 s reference
sweep, 64 link masses) serially in this process and on a LocalCluster of the machine's
cores (or --workers), against each other in the same run. The cluster's start-up is timed
apart from the sweep; the ratio is serial time over the parallel sweep's. Also prints the
per-run cost (serial time / runs).

    python benchmarks/sweep_scaling.py [--runs 64] [--workers N] [--model dynamic|static]
"""

import argparse
import os
import tempfile
import time

import numpy as np

from usrt.design_sweep import load_design, sweep

HERE = os.path.dirname(os.path.abspath(__file__))
EXAMPLES = os.path.join(os.path.dirname(HERE), "examples")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=64)
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    ap.add_argument("--model", choices=("static", "dynamic"), default="dynamic")
    args = ap.parse_args()
    from dask.distributed import LocalCluster

    masses = np.linspace(0.06, 0.09, args.runs)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "design.toml")
        with open(path, "w") as f:
            f.write(f'model = "{args.model}"\ntrajectories = ["{os.path.join(EXAMPLES, "sweep.csv")}"]\n'
                    f"[parameters]\nmass = [{', '.join(repr(float(m)) for m in masses)}]\n")
        design = load_design(path)
        start = time.perf_counter()
        sweep(design, os.path.join(tmp, "serial"), workers=0)
        serial = time.perf_counter() - start
        start = time.perf_counter()
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None)
        startup = time.perf_counter() - start
        try:
            start = time.perf_counter()
            sweep(design, os.path.join(tmp, "dask"), scheduler=cluster.scheduler_address)
            parallel = time.perf_counter() - start
        finally:
            cluster.close()
        same = open(os.path.join(tmp, "serial", "results.csv")).read().count("\n") == \
            open(os.path.join(tmp, "dask", "results.csv")).read().count("\n")
    print(f"{args.runs} runs, {args.model} model on examples/sweep.csv, {os.cpu_count()} cores")
    print(f"  serial (this process):        {serial:7.2f} s  ({serial / args.runs * 1e3:.0f} ms per run)")
    print(f"  LocalCluster, {args.workers} workers:      {parallel:7.2f} s  (+ {startup:.2f} s to start the cluster)")
    print(f"  speed-up: {serial / parallel:.2f}x ({serial / (parallel + startup):.2f}x with the start-up); "
          f"parallel efficiency {serial / parallel / args.workers:.0%}; tables {'alike' if same else 'DIFFER'}")


if __name__ == "__main__":
    main()
