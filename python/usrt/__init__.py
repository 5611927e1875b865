"""usrt: engine and control stack for the Universal-Spatial Robotic Tail.

The C++ engine lives in :mod:`usrt._core`; this package re-exports it.
"""

from usrt._core import (
    DEFAULT_K_CP,
    Parameters,
    StaticOptions,
    StaticResult,
    StaticTrajectory,
    Tail,
    __version__,
)
from usrt import springs

__all__ = [
    "DEFAULT_K_CP",
    "Parameters",
    "StaticOptions",
    "StaticResult",
    "StaticTrajectory",
    "Tail",
    "springs",
    "__version__",
]
