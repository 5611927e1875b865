"""usrt: engine and control stack for the Universal-Spatial Robotic Tail.

The C++ engine lives in :mod:`usrt._core`; this package re-exports it, with
:class:`usrt.Tail` its Python face (errors, pickling), and adds :func:`usrt.run`, which
solves a trajectory into a :class:`usrt.Solution`, :func:`usrt.view`, which shows one in
the browser, :func:`usrt.envelope` (what the tail can do at each frequency and direction)
and :func:`usrt.linearize` (its small-signal model).
"""

from usrt._core import (
    DEFAULT_K_CP,
    BaseMotion,
    BasePose,
    Body,
    BodyState,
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
from usrt.capability import envelope, linearize
from usrt.viewer import view
from usrt.errors import (BringUpError, ControlError, DriveFault, InputError, Interrupted, SimulationError, SolverError,
                         UsrtError)

__all__ = [
    "BaseMotion",
    "BasePose",
    "Body",
    "BodyState",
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
    "envelope",
    "linearize",
]
