"""``usrt-sweep DESIGN.toml``: every design of the design file on every trajectory, one
row each in ``results.csv`` (the inputs, then the outcome) -- or the .csv or .parquet
table ``--out`` names -- written as runs complete; run again with the same design and
table it skips the runs already there.

Exit status: 0 when every run ran (feasible or not), 1 when some run failed (its row has
the error), 2 for bad input or options, 130/143 when SIGINT/SIGTERM stopped it (the
finished rows kept).
"""

import argparse
import os
import sys

from usrt.batch_cli import add_fan_out_arguments, check_fan_out, checked_table, fail
from usrt.blas_threads import small_solves
from usrt.design_sweep.design_file import load_design
from usrt.design_sweep.sweep import RESULTS_CSV, sweep
from usrt.errors import InputError
from usrt.result_table import table_file
from usrt.stop_signals import run_stoppable

PROG = "usrt-sweep"


def build_parser():
    from usrt.cli import version_text

    p = argparse.ArgumentParser(prog=PROG, description="Run a design sweep: Parameters and module fields x "
                                "trajectories, one usrt.run each, summed up in results.csv.")
    p.add_argument("--version", action="version", version=version_text(PROG))
    p.add_argument("design", metavar="DESIGN.toml", help="the design file (see the README)")
    p.add_argument("--out", metavar="DIR|TABLE",
                   help="output folder (default usrt-out/<design name>/) for results.csv, or the table itself: "
                        "FILE.csv or FILE.parquet (pyarrow); the table is resumed")
    add_fan_out_arguments(p)
    p.add_argument("--quiet", action="store_true", help="no summary on stdout, no progress bar")
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    out = args.out or os.path.join("usrt-out", os.path.splitext(os.path.basename(args.design))[0])
    with small_solves(args.blas_threads):
        return run_stoppable(PROG, lambda: _main(args, out), f"the finished rows are in {table_file(out, RESULTS_CSV)}")


def _main(args, out):
    from usrt.cli import Progress

    try:
        check_fan_out(args)
        checked_table(out, RESULTS_CSV)
        design = load_design(args.design)
        progress = Progress(not args.quiet)
        try:
            table, skipped = sweep(design, out, workers=args.workers, scheduler=args.scheduler,
                                   progress=lambda done, total: progress.update("solve", done, total),
                                   blas_threads=args.blas_threads)
        finally:
            progress.close()
    except InputError as e:
        return fail(PROG, str(e))
    rows = table.sorted_rows()
    failed = [r for r in rows if r["status"] != "ok"]
    feasible = sum(r["feasible"] == "true" for r in rows)
    if not args.quiet:
        print(f"{PROG}: {len(rows)} runs ({skipped} already done), {feasible} feasible, {len(failed)} failed; "
              f"{table.path}")
    for r in failed:
        print(f"{PROG}: run {r['run']} ({r['trajectory']}, design {r['design']}) failed: {r['error']}",
              file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
