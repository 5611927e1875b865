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
    """The address of a LocalCluster of 2 worker processes, shared by the tests, closed at the end."""
    from usrt.fan_out import dask_available

    if not dask_available():
        pytest.skip("dask[distributed] (the sweep extra) is not installed")
    from dask.distributed import LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    try:
        yield cluster.scheduler_address
    finally:
        cluster.close()
