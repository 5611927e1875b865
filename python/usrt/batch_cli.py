"""What ``usrt-envelope`` and ``usrt-sweep`` share: the options that say where the runs go
(:mod:`usrt.fan_out`), the table ``--out`` names and the error line. Both write their rows
as they complete, so a stop by SIGINT or SIGTERM (:mod:`usrt.stop_signals`) keeps them."""

import os
import sys

from usrt.blas_threads import add_argument as add_blas_threads
from usrt.errors import InputError
from usrt.result_table import FORMATS, table_file, table_format


def add_fan_out_arguments(p):
    g = p.add_argument_group("where the runs go (Dask)")
    g.add_argument("--workers", type=int, metavar="N",
                   help="a LocalCluster of N worker processes (default: one per core); 0 runs serially, here")
    g.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask cluster's scheduler, e.g. tcp://host:8786")
    add_blas_threads(g)


def check_fan_out(args):
    if args.workers is not None and args.workers < 0:
        raise InputError(f"--workers {args.workers}: expected a whole number >= 0")
    if args.workers is not None and args.scheduler is not None:
        raise InputError("--workers and --scheduler: a cluster given by its scheduler has its own workers")


def checked_table(out, default_name):
    """The table ``--out`` names (:func:`usrt.result_table.table_file`), checked before
    anything runs.

    :raises InputError: its folder is a file, it is a folder, or Parquet without pyarrow."""
    path = table_file(out, default_name)
    table_format(path)
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise InputError(f"--out {out}: {folder} exists and is not a folder")
    if os.path.isdir(path):
        raise InputError(f"--out {out}: is a folder; a table is a file ({', '.join(FORMATS)})")
    return path


def fail(prog, message):
    print(f"{prog}: error: {message}", file=sys.stderr)
    return 2
