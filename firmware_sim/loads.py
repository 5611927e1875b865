"""Cable loads on a drive's motor shaft, as the torque (N m) the cable applies to it.

A tension T on a cable paid out by positive rotation (``direction = +1``) turns the
shaft in the positive sense: torque = direction * T * spool_radius / gear_ratio. That
is the torque the controller's feed-forward (``-direction * T * r / N``) cancels.
"""

from dataclasses import dataclass

import numpy as np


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


class TorqueProfile:
    """A load torque over module time, from samples (linear between them, held outside);
    ``t_offset`` is the module time of sample time 0 and may be set once a run starts."""

    def __init__(self, t, torque, t_offset=0.0):
        t, torque = np.asarray(t, float), np.asarray(torque, float)
        if t.shape != torque.shape or t.ndim != 1 or len(t) < 1:
            raise ValueError("the load profile needs 1-D time and value arrays of the same length")
        if np.any(np.diff(t) <= 0):
            raise ValueError("the load profile's times must increase strictly")
        if not (np.isfinite(t).all() and np.isfinite(torque).all()):
            raise ValueError("the load profile holds NaN or inf")
        self.t, self.torque = t.tolist(), torque.tolist()
        self.t_offset = t_offset
        self._k = 0  # the interval of the last call: the loop asks at increasing times

    def __call__(self, theta, omega, t):
        t -= self.t_offset
        ts, k = self.t, self._k
        if t <= ts[0]:
            return self.torque[0]
        if t >= ts[-1]:
            return self.torque[-1]
        if t < ts[k]:
            k = 0
        while ts[k + 1] < t:
            k += 1
        self._k = k
        s = (t - ts[k]) / (ts[k + 1] - ts[k])
        return self.torque[k] + s * (self.torque[k + 1] - self.torque[k])


def tension_profile(t, tension, spool_radius, gear_ratio, direction=1, t_offset=0.0):
    """A cable tension (N) over time, as the torque it puts on the motor shaft."""
    return TorqueProfile(t, direction * np.asarray(tension, float) * spool_radius / gear_ratio, t_offset)
