"""The tail as a MuJoCo model (MJCF), the exact passive moments MuJoCo lacks, the tail on
a robot model, and MuJoCo's view of the tail's load on its base.

``mjcf()`` writes XML with no MuJoCo installed; everything else needs it
(``pip install usrt[mujoco]``).
"""

from usrt.export.attach import AttachError, attach
from usrt.export.coordinates import TailCoordinates
from usrt.export.free_motion import FreeMotion
from usrt.export.mjcf import Keyframe, build, mjcf, names
from usrt.export.passive import ExactPassive, passive_callback, suspended
from usrt.export.reaction import base_reaction

__all__ = ["AttachError", "ExactPassive", "FreeMotion", "Keyframe", "TailCoordinates", "attach", "base_reaction", "build", "mjcf",
           "names", "passive_callback", "suspended"]
