"""What the drives report, as the tail's cables see it: position actual -> the length each
motor has paid out, torque actual -> the tension on its cable, through spool and gear.

Conventions as :mod:`usrt.control.actuation_module`: u = (counts - zero_counts) /
counts_per_metre (m), and a tension T loads the shaft with direction * T * spool_radius /
gear_ratio (the torque the feed-forward cancels). The shaft obeys J w' = tau + arm T - b w
(:class:`~usrt.control.motor_model.MotorModel`); the tension read is
T = (b w - tau) / arm, the friction taken out (at the default 1e-4 N m s/rad it is 29 N
of cable at 290 rad/s), w the backward difference of the positions reported. The rotor's
inertia is not: a torque actual sampled at the SYNC carries the position loop's
transient within the cycle, not the cycle's mean acceleration that the encoder shows
(over the reference sweep through firmware_sim's drives the reading's error correlates
with J w' at -0.24, not -1, and taking J w' out doubles it), so a reading during fast
motion is off by tens of newtons; the Kalman filter weighs it accordingly.

A cable's elasticity is the plant's law (:class:`usrt.ElasticPlant`): the shape asks for
delta(q) = u + e(T), e the elongation at tension T (linear past a toe); rigid cables
(stiffness None, the engine's model) have e = 0.
"""

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from usrt.control.motor_model import MotorModel
from usrt.errors import InputError


@dataclass
class CableElasticity:
    """The cables' axial law: T = k f(e), f(e) = e - b/2 past the toe band b = 2 toe_tension
    / k, e^2 / 2b within it (:class:`usrt.ElasticPlant`'s, without its damping, which a
    steady reading does not see). ``stiffness`` None: rigid."""

    stiffness: Optional[float] = None  # N/m
    toe_tension: float = 1.0           # N

    def __post_init__(self):
        k = self.stiffness
        if k is not None and not (isinstance(k, (int, float)) and math.isfinite(k) and k > 0):
            raise InputError(f"cable stiffness must be a finite number > 0 (N/m) or None (rigid), got {k!r}")
        if not (isinstance(self.toe_tension, (int, float)) and math.isfinite(self.toe_tension) and
                self.toe_tension >= 0):
            raise InputError(f"cable toe_tension must be a finite number >= 0 (N), got {self.toe_tension!r}")

    def elongation(self, T):
        """e(T), m, for tensions T >= 0 (negative readings are taken as 0)."""
        T = np.maximum(np.asarray(T, float), 0.0)
        if self.stiffness is None:
            return np.zeros_like(T)
        k, band = self.stiffness, 2.0 * self.toe_tension / self.stiffness
        return np.where(T >= self.toe_tension, T / k + 0.5 * band, np.sqrt(2.0 * band * T / k))

    def compliance(self, T):
        """de/dT, m/N: 1/k past the toe (rigid: 0); within the toe the slope of the root,
        capped at its value a tenth into the band (it is infinite at T = 0)."""
        T = np.maximum(np.asarray(T, float), 0.0)
        if self.stiffness is None:
            return np.zeros_like(T)
        k, band = self.stiffness, 2.0 * self.toe_tension / self.stiffness
        floor = 0.1 * self.toe_tension
        return np.where(T >= self.toe_tension, 1.0 / k, np.sqrt(0.5 * band / (k * np.maximum(T, floor))))


class CableReadings:
    """The cable side of each drive's report, for the motors of ``module`` (an
    :class:`~usrt.control.ActuationModule`) on a tail of ``n_segments``. ``motor``: the
    shaft's friction, one MotorModel for all or a list by motor (default
    firmware_sim's)."""

    def __init__(self, module, n_segments, motor=None):
        self.motors = module.motors
        self.n_segments = n_segments
        models = motor if isinstance(motor, (list, tuple)) else [motor or MotorModel()] * len(self.motors)
        if len(models) != len(self.motors):
            raise InputError(f"motor: one MotorModel for all or one a motor ({len(self.motors)}), got {len(models)}")
        self.place = tuple((m.cable - 1, m.segment - 1) for m in self.motors)
        self.per_metre = np.array([m.counts_per_metre() for m in self.motors])
        self.zero = np.array([m.zero_counts for m in self.motors], float)
        self.rad_per_count = np.array([2 * math.pi / m.counts_per_rev for m in self.motors])
        self.arm = np.array([m.direction * m.spool_radius / m.gear_ratio for m in self.motors])  # N m per N
        self.friction = np.array([mm.viscous_friction for mm in models])
        self._last = None  # (t, shaft angles, shaft rates) of the last reading

    def to_cables(self, per_motor):
        """A (motors,) array as a (3, n_segments) one [cable, segment]."""
        out = np.zeros((3, self.n_segments))
        for (j, k), v in zip(self.place, per_motor):
            out[j, k] = v
        return out

    def to_motors(self, per_cable):
        """A (3, n_segments) array as a (motors,) one."""
        per_cable = np.asarray(per_cable)
        return np.array([per_cable[j, k] for j, k in self.place])

    def paid_out(self, counts):
        """u (3, n_segments), m, from the positions actual (counts, by motor)."""
        return self.to_cables((np.asarray(counts, float) - self.zero) / self.per_metre)

    def counts(self, u):
        """The positions (counts, unrounded) that pay out u (3, n_segments)."""
        return self.to_motors(u) * self.per_metre + self.zero

    def reset(self):
        self._last = None

    def read(self, t, counts, torque):
        """One report: controller time ``t`` (s), positions actual (counts) and torques
        actual (N m at the shaft), by motor. Returns (u, T), (3, n_segments) each: paid-out
        lengths and cable tensions, the friction taken out of the torque (the shaft's rate
        from this report and the one before; zero for the first)."""
        counts = np.asarray(counts, float)
        theta = counts * self.rad_per_count
        if self._last is None:
            w = np.zeros_like(theta)
        elif t > self._last[0]:
            w = (theta - self._last[1]) / (t - self._last[0])
        else:  # two reports at one time: the rate from the last interval
            w = self._last[2]
        self._last = (t, theta, w)
        tension = (self.friction * w - np.asarray(torque, float)) / self.arm
        return self.paid_out(counts), self.to_cables(tension)
