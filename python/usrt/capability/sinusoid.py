"""One sinusoidal cable-space motion of the tail, simulated: the six cables' commanded
displacements delta_des(t) = a s(t) sin(2 pi f t) u(direction), every cable a sinusoid in
phase or in antiphase, eased in by a quintic smoothstep s over the first cycles, and run
through the dynamic model from its static start. The pattern u is the cables' motion per
radian of a uniform bend at the straight pose, J(0) n(direction): the amplitude a is the
bend per joint the motion makes to first order, and at small amplitude the motion is the
input of the small-signal model (:mod:`usrt.capability.small_signal`). Every cable plays
its sinusoid, the followers too, and the model's taut-set switching decides which of them
pull: a bend shortens every cable at second order, so a cable the motion pays out lies
slack beyond the shape the pulled ones make, and at large amplitudes the pulled ones bend
the tail further than a. ``motion="joint"`` plays the bend itself instead: q_des(t) =
a s(t) sin(2 pi f t) n mapped by the kinematics into the cables, delta(q_des(t)) (every
cable at the displacement the bend gives, so not a sinusoid beyond first order). What a
run measures is taken over the last cycles, once the start has died away."""

from dataclasses import dataclass

import numpy as np

from usrt import _core
from usrt.capability import motor_limits
from usrt.capability.small_signal import bend_direction


@dataclass(frozen=True)
class Cycles:
    """How a run is laid out in periods: eased in, left to settle, then measured."""

    ramp: float = 1.0
    settle: float = 1.0
    measure: float = 2.0
    samples: int = 64    # output samples per period

    @property
    def total(self):
        return self.ramp + self.settle + self.measure


def pattern(tail, direction):
    """u: the cables' displacements per radian of a uniform bend in ``direction`` at the
    straight pose, J(0) n (:func:`bend_direction`), (3, n_segments) m/rad."""
    u = tail.cable_jacobian(np.zeros(tail.nq)) @ bend_direction(direction, tail.n_links)
    return u.reshape(tail.n_segments, 3).T   # the Jacobian's rows are delta.T.ravel() order: [segment][cable]


MOTIONS = ("cable", "joint")


def commanded(tail, frequency_hz, direction, amplitude, cycles, t, motion="cable"):
    """delta_des at t (samples,), its rate and acceleration: (samples, 3, n_segments), m,
    m/s, m/s^2, exact (not differenced); ``motion`` one of MOTIONS (see the module)."""
    from usrt.control.actuation_module import smoothstep  # (the control layer loads python-can: only when run)

    w = 2 * np.pi * frequency_hz
    ramp = cycles.ramp / frequency_hz
    x = np.clip(t / ramp, 0.0, 1.0)
    inside = (t < ramp)
    s = smoothstep(x)
    ds = np.where(inside, 30.0 * x * x * (1 - x) ** 2 / ramp, 0.0)
    dds = np.where(inside, 60.0 * x * (1 - x) * (1 - 2 * x) / ramp ** 2, 0.0)
    sin, cos = np.sin(w * t), np.cos(w * t)
    g = s * sin
    dg = ds * sin + s * w * cos
    ddg = dds * sin + 2 * ds * w * cos - s * w * w * sin
    if motion == "cable":
        u = amplitude * pattern(tail, direction)
        return tuple(h[:, None, None] * u for h in (g, dg, ddg))
    if motion != "joint":
        raise ValueError(f"motion {motion!r}: expected one of {', '.join(MOTIONS)}")
    n = bend_direction(direction, tail.n_links)
    q, v, a = (amplitude * np.outer(h, n) for h in (g, dg, ddg))
    S = tail.n_segments
    delta = np.empty((len(t), 3, S))
    rate, acc = np.empty_like(delta), np.empty_like(delta)
    for i in range(len(t)):
        J = tail.cable_jacobian(q[i])
        delta[i] = tail.cable_displacements(q[i])
        rate[i] = (J @ v[i]).reshape(S, 3).T
        acc[i] = (J @ a[i] + tail.cable_jacobian_dot_qdot(q[i], v[i])).reshape(S, 3).T
    return delta, rate, acc


@dataclass
class SinusoidRun:
    """A simulated sinusoidal cable-space motion: the measured window's arrays and figures."""

    t: np.ndarray              # (samples,) s, the measured window
    body_wrench: np.ndarray    # (samples, 6) N, N m
    tip: np.ndarray            # (samples, 3) m
    usage: dict                # motor_limits.usage over the whole run
    peak_moment: float         # N m: largest |M_b - mean M_b| in the window
    rms_moment: float          # N m: RMS of |M_b - mean M_b| in the window
    peak_total_moment: float   # N m: largest |M_b| (the tail's weight included)
    tip_amplitude: float       # m: largest |tip - mean tip| in the window
    cable_amplitude: float     # m: largest |delta_des| of any cable over the run


def simulate(tail, module, frequency_hz, direction, amplitude, cycles=Cycles(), options=None, motion="cable"):
    """Simulate the motion; :raises usrt.SimulationError: when the dynamic model fails."""
    period = 1.0 / frequency_hz
    n = int(round(cycles.total * cycles.samples)) + 1
    t = np.linspace(0.0, cycles.total * period, n)
    delta, rate, acc = commanded(tail, frequency_hz, direction, amplitude, cycles, t, motion)
    trajectory = _core.Trajectory(t, delta_des=delta)
    res = tail.simulate(trajectory, t, options=options)
    used = motor_limits.usage(module, tail.params.beta_lim, delta, rate, acc, np.asarray(res.motor_tensions),
                              np.asarray(res.q))
    window = t >= t[-1] - cycles.measure * period - 1e-12
    W = np.asarray(res.body_wrench)[window]
    dM = W[:, 3:] - W[:, 3:].mean(axis=0)
    size = np.linalg.norm(dM, axis=1)
    tip = np.array([tail.kinematics(q)["disks"][-1] for q in np.asarray(res.q)[window]])
    return SinusoidRun(t=t[window], body_wrench=W, tip=tip, usage=used, peak_moment=float(size.max()),
                       rms_moment=float(np.sqrt(np.mean(size ** 2))),
                       peak_total_moment=float(np.linalg.norm(W[:, 3:], axis=1).max()),
                       tip_amplitude=float(np.linalg.norm(tip - tip.mean(axis=0), axis=1).max()),
                       cable_amplitude=float(np.abs(delta).max()))


def first_harmonic(t, x, frequency_hz):
    """The complex amplitude X of x(t) ~ Re(X e^{i w t}) + mean over whole periods of t,
    by least squares on (1, cos, sin): x (samples,) or (samples, m)."""
    w = 2 * np.pi * frequency_hz
    A = np.stack([np.ones_like(t), np.cos(w * t), np.sin(w * t)], axis=1)
    coef, *_ = np.linalg.lstsq(A, np.asarray(x, float), rcond=None)
    return coef[1] - 1j * coef[2]
