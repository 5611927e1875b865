"""usrt: engine and control stack for the Universal-Spatial Robotic Tail.

The C++ engine lives in :mod:`usrt._core`; this package re-exports it.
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
    Tail,
    Trajectory,
    __version__,
)
from usrt import springs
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
    "StaticOptions",
    "StaticResult",
    "StaticTrajectory",
    "Tail",
    "Trajectory",
    "springs",
    "__version__",
]
