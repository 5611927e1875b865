"""usrt: engine and control stack for the Universal-Spatial Robotic Tail.

The C++ engine lives in :mod:`usrt._core`; this package re-exports it.
"""

from usrt._core import (
    DEFAULT_K_CP,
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
from usrt.errors import SimulationError

__all__ = [
    "DEFAULT_K_CP",
    "Parameters",
    "SimulationError",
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
