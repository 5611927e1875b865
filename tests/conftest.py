import os
import sys

import numpy as np
import pytest

import usrt

from helpers import ROOT

sys.path.insert(0, os.path.join(ROOT, "benchmarks"))  # the NumPy reference model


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
