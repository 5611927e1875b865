"""Control layer: from solved cable trajectories to motor setpoints (and, later, CAN)."""

from usrt.control.actuation_module import ActuationModule, Motor, Setpoints, SetpointLimitError

__all__ = ["ActuationModule", "Motor", "Setpoints", "SetpointLimitError"]
