import os
import sys

# one BLAS thread in this process and the ones it starts, set before NumPy loads OpenBLAS: the
# suite's matrices are small, and on a shared 2-core machine OpenBLAS's spinning threads made
# a small L-BFGS-B solve (usrt.springs.design) ~10x slower; with pytest-xdist's two workers
# they would also compete for the same cores
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import usrt  # noqa: E402

from helpers import ROOT  # noqa: E402

sys.path.insert(0, os.path.join(ROOT, "benchmarks"))  # the NumPy reference model


def pytest_collection_modifyitems(config, items):
    """On pytest-xdist (``--dist loadgroup``): the wall-clock tests (marked, or on a drive
    served in a thread: tests/hil/conftest.py's served_module; the ones on the kernel's one
    vcan0) in one group, so they run one after another on one worker, never against each
    other (the other worker still shares the cores with them); the tests of
    the shared Dask cluster in another, so one worker starts it; every other test with its
    module's, so a module's fixtures are made once."""
    if not config.pluginmanager.hasplugin("xdist"):
        return
    for item in items:
        if item.get_closest_marker("wall_clock") or "served_module" in item.fixturenames:
            group = "wall_clock"
        elif "dask_scheduler" in item.fixturenames:
            group = "dask"
        else:
            group = item.nodeid.split("::")[0]
        item.add_marker(pytest.mark.xdist_group(group))


@pytest.fixture
def tail():
    return usrt.Tail(usrt.Parameters())


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)




@pytest.fixture(scope="session")
def dask_scheduler():
    """The address of the LocalCluster usrt starts (usrt.fan_out.local_cluster), of 2 worker
    processes, shared by the tests; closed at the end, and its processes with it."""
    from usrt.fan_out import dask_available, local_cluster

    if not dask_available():
        pytest.skip("dask[distributed] (the sweep extra) is not installed")
    import psutil

    def children():
        # (multiprocessing's resource tracker stays with this process, as it does after any Pool)
        return {p.pid for p in psutil.Process().children(recursive=True)
                if p.is_running() and p.status() != psutil.STATUS_ZOMBIE and "resource_tracker" not in " ".join(p.cmdline())}

    before = children()
    cluster = local_cluster(2)
    try:
        yield cluster.scheduler_address
    finally:
        cluster.close()
    assert children() <= before, "the cluster's processes outlived it"
