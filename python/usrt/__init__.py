"""usrt: engine and control stack for the Universal-Spatial Robotic Tail.

The C++ engine lives in :mod:`usrt._core`; this package re-exports it, with
:class:`usrt.Tail` its Python face (errors, pickling), and adds :func:`usrt.run`, which
solves a trajectory into a :class:`usrt.Solution`, and :func:`usrt.view`, which shows
one in the browser.
"""

from usrt._core import (
    DEFAULT_K_CP,
    ElasticPlant,
    Parameters,
    SimulationOptions,
    SimulationResult,
    StaticOptions,
    StaticResult,
    StaticTrajectory,
    Trajectory,
    __version__,
)
from usrt import springs
from usrt.tail import Tail
from usrt.solution import Solution
from usrt.run_trajectory import run
from usrt.viewer import view
from usrt.errors import (BringUpError, ControlError, DriveFault, InputError, Interrupted, SimulationError, SolverError,
                         UsrtError)

__all__ = [
    "BringUpError",
    "ControlError",
    "DEFAULT_K_CP",
    "DriveFault",
    "ElasticPlant",
    "InputError",
    "Interrupted",
    "Parameters",
    "SimulationError",
    "SolverError",
    "UsrtError",
    "SimulationOptions",
    "SimulationResult",
    "Solution",
    "StaticOptions",
    "StaticResult",
    "StaticTrajectory",
    "Tail",
    "Trajectory",
    "run",
    "springs",
    "view",
    "__version__",
]
