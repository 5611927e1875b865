"""The drive's motor and position loop as numbers: what firmware_sim's drives simulate and
the MuJoCo export refers to the cable (:mod:`usrt.export.actuators`). SI, at the motor
shaft: J w' = tau + tau_cable - b w, tau = clamp(Kp (theta_ref - theta) + Kd (w_ref - w)
+ tau_offset, +-tau_max), Kp = J (2 pi f)^2, Kd = 2 zeta J (2 pi f)."""

from dataclasses import dataclass


@dataclass
class MotorModel:
    rotor_inertia: float = 2e-5      # kg m^2 at the motor, spool and gearbox reflected
    viscous_friction: float = 1e-4   # N m s / rad
    peak_torque: float = 1.0         # N m, the power stage (0x6072 may lower it)
    counts_per_rev: int = 4096       # encoder, reported in 0x608F
    loop_rate_hz: float = 2000.0     # position loop
    bandwidth_hz: float = 40.0       # position loop
    damping_ratio: float = 1.0
    initial_counts: int = 0          # encoder reading at power-up
