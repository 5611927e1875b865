"""Design sweeps (``usrt-sweep``): a grid or random sample of Parameters and module fields
x a set of trajectories, one :func:`usrt.run` each, summed up in one table."""

from usrt.design_sweep.design_file import Design, load_design
from usrt.design_sweep.sweep import RESULTS_CSV, sweep

__all__ = ["Design", "RESULTS_CSV", "load_design", "sweep"]
