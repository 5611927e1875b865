"""Many independent runs, serially or on Dask (``dask.distributed``, the ``sweep`` extra):
a ``LocalCluster`` of this machine's cores by default, an existing cluster by its
scheduler's address, or in this process (``workers=0``).

A task is a plain, picklable value (dicts of numbers and strings: parameters travel as
their fields and each worker rebuilds its Tail) handed to a module-level function, so a
result depends on the task alone, wherever it runs. A task that raises is returned as
its error, and the others go on; results come back as they complete."""

import os
import traceback
from dataclasses import dataclass
from typing import Any, Optional

from usrt.blas_threads import checked_threads, small_solves
from usrt.errors import InputError


@dataclass
class Outcome:
    """One task's end: its key, and its value or the error that stopped it."""

    key: Any
    value: Any = None
    error: Optional[str] = None   # "ExceptionType: message" when the task failed


def guarded(fn, task, blas_threads=None):
    """fn(task), or the error it raised, as an Outcome's (value, error); the BLAS
    libraries' threads as :func:`usrt.blas_threads.small_solves` sets them (``blas_threads``:
    the user's count, None: one, or the environment's -- a Dask worker's says one)."""
    try:
        with small_solves(blas_threads):
            return fn(task), None
    except Exception as e:  # the task's failure is its result: the sweep goes on
        last = traceback.extract_tb(e.__traceback__)[-1] if e.__traceback__ else None
        where = f" ({os.path.basename(last.filename)}:{last.lineno})" if last is not None else ""
        return None, f"{type(e).__name__}: {e}{where}"


def dask_available():
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        return False
    return True


def _client(workers, scheduler):
    try:
        from dask.distributed import Client
    except ImportError:
        raise InputError("Dask is not installed: pip install 'usrt[sweep]' (dask[distributed]), or run serially "
                         "with --workers 0") from None
    if scheduler is not None:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError) as e:
            raise InputError(f"--scheduler {scheduler}: no Dask scheduler answers there ({e})") from None
    cluster = local_cluster(workers)
    return Client(cluster), cluster


def local_cluster(workers=None):
    """The LocalCluster the runs go to without a scheduler: ``workers`` processes (default
    one per core) of one thread each (the engine runs a task on one core), no dashboard. The
    scheduler's HTTP server (health, metrics) still starts: on a free local port, since its
    default, 8787, may be another cluster's (Dask then warns and moves)."""
    from dask.distributed import LocalCluster

    return LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                        dashboard_address=None, scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})


def run_all(fn, tasks, workers=None, scheduler=None, progress=None, blas_threads=None):
    """Yield an Outcome per ``(key, task)`` of ``tasks`` as each completes: ``fn(task)`` in
    this process when ``workers == 0``, else on Dask (``scheduler``: an existing cluster's
    address; otherwise a LocalCluster of ``workers`` processes, default one per core, closed
    when the iteration ends, interrupted or not). ``progress(done, total)`` after each
    outcome has been taken. ``blas_threads``: the BLAS threads of each task (default one,
    or as the environment sets them: :func:`usrt.blas_threads.small_solves`).

    :raises InputError: for ``workers`` or ``blas_threads`` that is not a whole number (>= 0, >= 1)."""
    tasks = list(tasks)
    try:
        checked_threads(blas_threads, "blas_threads")
    except ValueError as e:
        raise InputError(str(e)) from None
    report = progress or (lambda done, total: None)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 0):
        raise InputError(f"workers {workers!r}: expected a whole number >= 0 (0: serially, in this process)")
    if workers == 0 and scheduler is None:
        for done, (key, task) in enumerate(tasks, 1):
            value, error = guarded(fn, task, blas_threads)
            yield Outcome(key, value, error)
            report(done, len(tasks))
        return
    from dask.distributed import as_completed

    client, cluster = _client(workers, scheduler)
    try:
        futures = {client.submit(guarded, fn, task, blas_threads, pure=False): key for key, task in tasks}
        done = 0
        for future in as_completed(futures):
            key = futures.pop(future)
            try:
                value, error = future.result()
            except Exception as e:  # the worker itself died (KilledWorker) or the task could not be sent
                value, error = None, f"{type(e).__name__}: {e}"
            done += 1
            yield Outcome(key, value, error)
            report(done, len(tasks))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
