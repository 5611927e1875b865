"""The BLAS libraries' threads around usrt's loops of small dense solves.

usrt's loops solve matrices of a few to a few hundred rows, thousands of times: the spring
design's L-BFGS-B and Newton steps (:func:`usrt.springs.design`), the body-moment plan's
Levenberg-Marquardt steps (:func:`usrt.control.plan_moment`), each run of a sweep or an
envelope (:func:`usrt.fan_out.run_all`, in this process or on a Dask worker). On matrices
that small a multi-threaded BLAS (OpenBLAS by default, one thread per core) gains nothing,
and its idle threads spin for the cores the solve needs: on a busy machine they cost the
solve several times its own time (README, "BLAS threads", has the figures).

Inside :func:`small_solves` the BLAS libraries therefore run on one thread
(``threadpoolctl``: the loaded libraries' own setting, whatever was imported first), unless
the user chose: a count given to it (the CLIs' ``--blas-threads``) is used instead, and so is
a count chosen further out; a BLAS variable set in the environment (:data:`USER_VARIABLES`)
is left alone, as the libraries read it. The setting before is restored on the way out.

The BLAS libraries' threads are the process's, not a thread's: blocks open at once in
several threads share one setting -- the count of the block entered last of those still
open -- and the setting from before the first of them is restored when the last one ends,
in whichever order they end.
"""

import argparse
import os
import threading
from contextlib import contextmanager
from contextvars import ContextVar

#: the variables by which a user sets the BLAS libraries' threads (OpenBLAS reads the first
#: three, MKL ``MKL_NUM_THREADS`` and ``OMP_NUM_THREADS``, BLIS ``BLIS_NUM_THREADS``)
USER_VARIABLES = ("OPENBLAS_NUM_THREADS", "GOTO_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
                  "BLIS_NUM_THREADS")

# the count chosen by an enclosing small_solves(threads) (a CLI's --blas-threads), for the ones inside it
_chosen = ContextVar("usrt_blas_threads", default=None)

_lock = threading.Lock()
_open = []        # (count, token) of each block open in any thread, in the order they were entered
_original = None  # the first open block's limiter: it restores the setting from before it


def user_setting(environ=None):
    """``(variable, value)``: the first of :data:`USER_VARIABLES` set (non-empty) in
    ``environ`` (default ``os.environ``), or None."""
    environ = os.environ if environ is None else environ
    for name in USER_VARIABLES:
        if environ.get(name, "").strip():
            return name, environ[name]
    return None


def checked_threads(threads, what="threads"):
    """``threads`` (None, or a whole number >= 1), or ValueError naming ``what``."""
    if threads is None:
        return None
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"{what} {threads!r}: expected a whole number of BLAS threads >= 1")
    return threads


@contextmanager
def small_solves(threads=None):
    """The BLAS libraries' threads for a loop of small solves: ``threads`` when given, else
    the count an enclosing ``small_solves(threads)`` chose, else as the environment sets them
    (any of :data:`USER_VARIABLES`), else one.

    :raises ValueError: for ``threads`` that is not a whole number >= 1."""
    threads = checked_threads(threads)
    if threads is None:
        threads = _chosen.get()
    if threads is None and user_setting() is not None:
        yield
        return
    import scipy.linalg  # noqa: F401  (SciPy's own BLAS, loaded now so that it is limited with NumPy's)
    from threadpoolctl import threadpool_limits

    global _original
    entry = (threads or 1, object())
    with _lock:
        if not _open:
            _original = threadpool_limits(limits=entry[0], user_api="blas")
        elif _open[-1][0] != entry[0]:
            threadpool_limits(limits=entry[0], user_api="blas")
        _open.append(entry)
    token = _chosen.set(threads) if threads is not None else None
    try:
        yield
    finally:
        if token is not None:
            _chosen.reset(token)
        with _lock:
            last = _open[-1] is entry
            del _open[next(i for i, e in enumerate(_open) if e is entry)]
            if not _open:
                _original.restore_original_limits()
                _original = None
            elif last and _open[-1][0] != entry[0]:
                threadpool_limits(limits=_open[-1][0], user_api="blas")


def add_argument(parser):
    """The CLIs' ``--blas-threads N``: the count for :func:`small_solves` (default None:
    one, or as the environment sets them)."""
    def count(text):
        try:
            return checked_threads(int(text))
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number of threads >= 1") from None

    parser.add_argument("--blas-threads", type=count, metavar="N",
                        help="BLAS threads in the small dense solves (default 1, or as OPENBLAS_NUM_THREADS, "
                             "OMP_NUM_THREADS, MKL_NUM_THREADS or BLIS_NUM_THREADS says when one is set)")
