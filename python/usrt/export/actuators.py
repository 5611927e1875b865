"""The cable drives as MuJoCo tendon actuators: a pull-only position servo on each cable
tendon's length, with the gains of the drive's position loop referred to the cable.

A drive (firmware_sim's model, MotorModel) closes a position loop on the motor shaft:
tau = Kp (theta_ref - theta) + Kd (w_ref - w), Kp = J (2 pi f)^2, Kd = 2 zeta J (2 pi f),
clamped to the torque limit. The shaft turns N / r rad per metre of cable (gear ratio N,
spool radius r) and a cable tension T loads it with T r / N, so at the cable the loop is

    F = kp (L_ref - L) - kv L',   kp = Kp (N / r)^2,   kv = Kd (N / r)^2,
    |F| <= tau_max N / r,

F along the tendon (negative: pulling). The actuator's force range is [-tau_max N / r, 0]:
a cable pulls, never pushes. Left out: the rotor and spool inertia (J (N / r)^2 at the
cable, 20 kg for the defaults; as tendon armature it would drag the tail even when the
cable is slack), the loop's sampling and the torque feed-forward.

The control is the tendon length L_ref = tie_off_k L_H2H0 + delta_cmd; its range is the
cable displacement over the stop-free range of every joint (beta <= beta_lim), plus the
module's slack margin for paying a follower out, within the motor's position limit.
"""

import math
from dataclasses import dataclass

import numpy as np

from usrt import _core
from usrt.control.motor_model import MotorModel


@dataclass
class CableServo:
    """One motor's actuator on one cable: gains and ranges at the cable (SI)."""

    name: str             # the motor's name in the module file
    segment: int          # 1-based
    cable: int            # 1-based
    kp: float             # N/m
    kv: float             # N s/m
    force_limit: float    # N, the largest tension
    ctrl_range: tuple     # (low, high) tendon length, m


def _motor_model(motor_model, node_id):
    if motor_model is None:
        return MotorModel()
    return motor_model.get(node_id) if isinstance(motor_model, dict) else motor_model


def displacement_range(params, samples=360, rings=8):
    """Extremes of every cable displacement over the stop-free range of every joint:
    (3, n_segments) arrays (low, high), m. A subsegment's chord depends on its own joint
    only, so the extremes are sums over the joints of each joint's extremes, found on a
    polar grid of bend angle (0..beta_lim) and bend direction."""
    tail = _core.Tail(params)
    n, beta_lim = params.n_links, params.beta_lim
    beta = np.repeat(np.linspace(0.0, beta_lim, rings + 1)[1:], samples)
    psi = np.tile(np.linspace(0.0, 2 * math.pi, samples, endpoint=False), rings)
    # the bend (beta, psi) as universal-joint angles: Q e_z = (sin b cos p, sin b sin p, cos b)
    theta = -np.arcsin(np.sin(beta) * np.sin(psi))
    phi = np.arctan2(np.sin(beta) * np.cos(psi), np.cos(beta))
    rest = tail.cable_displacements(np.zeros(2 * n))
    low, high = rest.copy(), rest.copy()
    for i in range(n):
        q = np.zeros(2 * n)
        change = np.empty((len(beta),) + rest.shape)
        for s in range(len(beta)):
            q[i], q[n + i] = phi[s], theta[s]
            change[s] = tail.cable_displacements(q) - rest
        low += np.minimum(change.min(axis=0), 0.0)
        high += np.maximum(change.max(axis=0), 0.0)
    return low, high


def cable_servos(params, module, motor_model=None):
    """A CableServo per motor of ``module`` (usrt.control.ActuationModule), in its order.
    ``motor_model``: the drives' firmware_sim.MotorModel (one, or a dict by node id;
    default firmware_sim's)."""
    low, high = displacement_range(params)
    servos = []
    for m in module.motors:
        model = _motor_model(motor_model, m.node_id)
        w = 2 * math.pi * model.bandwidth_hz
        ratio = m.gear_ratio / m.spool_radius          # motor rad per metre of cable
        kp_motor = model.rotor_inertia * w * w
        kd_motor = 2 * model.damping_ratio * model.rotor_inertia * w
        k, j = m.segment - 1, m.cable - 1
        rest_length = params.tie_off[k] * params.l_h2h0
        reach = m.position_limit / abs(m.counts_per_metre())   # m of cable either way
        lo = max(low[j, k], -reach)
        hi = min(high[j, k] + module.slack_margin, reach)
        servos.append(CableServo(name=m.name, segment=m.segment, cable=m.cable, kp=kp_motor * ratio ** 2,
                                 kv=kd_motor * ratio ** 2, force_limit=m.torque_limit * ratio,
                                 ctrl_range=(rest_length + lo, rest_length + hi)))
    return servos


def hold_controls(params, servos, delta, T, taut, slack_margin):
    """The controls that hold a static solution: a taut cable's servo is set T / kp short
    of the solved length so that it pulls with T; a slack one pays out ``slack_margin``
    beyond it. ``delta``, ``T`` (3, n_segments), ``taut`` the taut cables of each segment
    (as ``StaticResult.taut``). Clipped to each control range."""
    ctrl = []
    for s in servos:
        k, j = s.segment - 1, s.cable - 1
        length = params.tie_off[k] * params.l_h2h0 + delta[j, k]
        target = length - T[j, k] / s.kp if s.cable in taut[k] else length + slack_margin
        ctrl.append(min(max(target, s.ctrl_range[0]), s.ctrl_range[1]))
    return ctrl

