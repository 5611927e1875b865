"""BLAS threads around usrt's loops of small dense solves (usrt.blas_threads): each command
run as a user runs it, with the default (one BLAS thread in the loops) against ``--blas-threads
N`` with N the cores (OpenBLAS's own default, what the loops ran with before), alternating,
medians of the wall time and of the CPU time (the command's user + system, all its threads),
and their ratios; then the spring design alone in this process, the same two ways. The
machine's load average before and after is printed: the spinning threads cost most on a busy
machine, so the figures are this machine's at that load.

    python benchmarks/blas_threads.py [--repeats 5] [--json FILE]
"""

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import usrt
from usrt.blas_threads import small_solves
from usrt.springs import design

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CORES = os.cpu_count() or 1


def commands(folder):
    """(name, argv) of the commands timed: their small-solve loops are the springs' L-BFGS-B
    and Newton steps (usrt-springs; usrt-sweep's spring designs, run serially) and the
    body-moment plan's Levenberg-Marquardt steps."""
    examples = os.path.join(ROOT, "examples")
    return [
        ("usrt-springs", ["usrt.springs_cli", "--json"]),
        ("usrt-sweep --workers 0", ["usrt.design_sweep.cli", os.path.join(examples, "design.toml"), "--workers", "0",
                                    "--quiet", "--out", os.path.join(folder, "sweep")]),
        ("usrt-body-moment --iterations 4", ["usrt.body_moment_cli", os.path.join(examples, "yaw_turn_moment.csv"),
                                             "--iterations", "4", "--quiet", "--out", os.path.join(folder, "moment")]),
    ]


def timed(argv, folder):
    """(wall s, CPU s) of ``python -m argv`` (its output discarded, its folder cleared first)."""
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                                             "MKL_NUM_THREADS", "BLIS_NUM_THREADS",
                                                             "GOTO_NUM_THREADS")}
    for sub in ("sweep", "moment"):
        subprocess.run(["rm", "-rf", os.path.join(folder, sub)], check=True)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m"] + argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                          text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode not in (0, 1):  # 1: a target not tracked in 4 iterations is still a timed run
        raise SystemExit(f"{' '.join(argv)}: exit {done.returncode}: {done.stderr}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def in_process(threads, repeats):
    """Medians (wall s, CPU s) of the four optimised spring designs in this process."""
    params = usrt.Parameters()
    walls, cpus = [], []
    for _ in range(repeats):
        with small_solves(threads):
            start, cpu = time.perf_counter(), time.process_time()
            for method in ("vertical", "horizontal"):
                for constrained in (True, False):
                    design(params, method, constrained)
            walls.append(time.perf_counter() - start)
            cpus.append(time.process_time() - cpu)
    return statistics.median(walls), statistics.median(cpus)


def load():
    return " ".join(open("/proc/loadavg").read().split()[:3]) if os.path.exists("/proc/loadavg") else "unknown"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--json", metavar="FILE", help="write the figures as JSON too")
    args = p.parse_args(argv)
    results = {"cores": CORES, "load_before": load()}
    print(f"BLAS threads in the small solves: 1 (the default) against {CORES} (--blas-threads {CORES}, OpenBLAS's "
          f"default); medians of {args.repeats}; load average {results['load_before']}")
    with tempfile.TemporaryDirectory() as folder:
        for name, argv_ in commands(folder):
            runs = {1: [], CORES: []}
            for _ in range(args.repeats):
                for threads in (CORES, 1):
                    runs[threads].append(timed(argv_ + ["--blas-threads", str(threads)], folder))
            row = {}
            for threads, got in runs.items():
                row[threads] = (statistics.median(w for w, _ in got), statistics.median(c for _, c in got))
            results[name] = {f"{t}_threads": {"wall_s": w, "cpu_s": c} for t, (w, c) in row.items()}
            print(f"  {name:32s} wall {row[CORES][0]:6.2f} -> {row[1][0]:6.2f} s ({row[CORES][0] / row[1][0]:4.2f}x), "
                  f"CPU {row[CORES][1]:6.2f} -> {row[1][1]:6.2f} s ({row[CORES][1] / row[1][1]:4.2f}x)")
    many, one = in_process(CORES, 3 * args.repeats), in_process(1, 3 * args.repeats)
    results["springs.design in process"] = {f"{CORES}_threads": {"wall_s": many[0], "cpu_s": many[1]},
                                            "1_threads": {"wall_s": one[0], "cpu_s": one[1]}}
    print(f"  {'springs.design x4, in process':32s} wall {1e3 * many[0]:6.1f} -> {1e3 * one[0]:6.1f} ms "
          f"({many[0] / one[0]:4.1f}x), CPU {1e3 * many[1]:6.1f} -> {1e3 * one[1]:6.1f} ms ({many[1] / one[1]:4.1f}x)")
    results["load_after"] = load()
    print(f"  load average after: {results['load_after']}")
    if args.json:
        with open(args.json, "w") as out:
            json.dump(results, out, indent=1)


if __name__ == "__main__":
    main()
