"""Cable loads on a drive's motor shaft, as the torque (N m) the cable applies to it.

A tension T on a cable paid out by positive rotation (``direction = +1``) turns the
shaft in the positive sense: torque = direction * T * spool_radius / gear_ratio. That
is the torque the controller's feed-forward (``-direction * T * r / N``) cancels.
The drive's loop reads a ConstantLoad's torque once an advance, evaluates a TorqueProfile
in C++ and calls any other load each substep.
"""

from dataclasses import dataclass

import numpy as np

import usrt._core


@dataclass
class ConstantLoad:
    torque: float = 0.0  # N m

    def __call__(self, theta, omega, t):
        return self.torque


@dataclass
class SpringLoad:
    """A cable on an elastic load: torque = -stiffness * (theta - rest) + preload."""

    stiffness: float  # N m / rad at the motor shaft
    rest: float = 0.0  # rad
    preload: float = 0.0  # N m

    def __call__(self, theta, omega, t):
        return self.preload - self.stiffness * (theta - self.rest)


class TorqueProfile(usrt._core.TorqueProfile):
    """A load torque over module time, from samples (linear between them, held outside);
    ``t_offset`` is the module time of sample time 0 and may be set once a run starts. The
    engine's (:class:`usrt._core.TorqueProfile`): the drive's loop evaluates it in C++."""

    def __init__(self, t, torque, t_offset=0.0):
        t, torque = np.asarray(t, float), np.asarray(torque, float)
        if t.ndim != 1 or torque.ndim != 1:
            raise ValueError("the load profile needs 1-D time and value arrays of the same length")
        super().__init__(t.tolist(), torque.tolist(), t_offset)

    def __call__(self, theta, omega, t):
        return self.at(t)

    def __reduce__(self):  # pickle, copy and deepcopy: the samples and the offset (the engine's has none)
        return type(self), (self.t, self.torque, self.t_offset)


def tension_profile(t, tension, spool_radius, gear_ratio, direction=1, t_offset=0.0):
    """A cable tension (N) over time, as the torque it puts on the motor shaft."""
    return TorqueProfile(t, direction * np.asarray(tension, float) * spool_radius / gear_ratio, t_offset)
