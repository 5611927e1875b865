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


