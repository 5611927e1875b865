"""Helpers of the hardware-in-the-loop tests: trajectories to stream, fault plans, checks."""

import os

import numpy as np
import pytest

import usrt
from firmware_sim import FaultPlan

from helpers import sweep_q

VCAN0 = os.path.exists("/sys/class/net/vcan0")
needs_vcan0 = pytest.mark.skipif(not VCAN0, reason="no vcan0 (ip link add dev vcan0 type vcan && "
                                                   "ip link set up vcan0); this kernel may have no CAN support")

STATE_AFTER_STOP = ("QUICK STOP ACTIVE", "FAULT")


def solved_sweep(module):
    """The reference sweep solved by the static model, as setpoints at the cycle rate."""
    tail = usrt.Tail(usrt.Parameters())
    t, q = sweep_q()
    delta = np.array([tail.cable_displacements(x) for x in q])
    sol = tail.static_trajectory(delta)
    assert sol.converged.all()
    return module.setpoints(*module.resample(t, delta, sol.T, sol.taut))


def smooth_move(module, seconds=1.0, amplitude=0.004, tension=2.0):
    """Every cable out and back by ``amplitude`` m (1 - cos), all six taut at ``tension`` N."""
    t = np.linspace(0.0, seconds, 101)
    delta = np.zeros((len(t), 3, 2))
    delta[:] = (0.5 * amplitude * (1 - np.cos(2 * np.pi * t / seconds)))[:, None, None]
    T = np.full_like(delta, tension)
    taut = [((1, 2, 3), (1, 2, 3))] * len(t)  # all six taut: no slack margins
    return module.setpoints(*module.resample(t, delta, T, taut))


def faults(*specs, seed=0):
    plan = FaultPlan(seed=seed)
    for spec in specs:
        plan.add(spec)
    return plan


def log_is_complete(controller):
    """One entry per cycle, in order, up to the last cycle stepped."""
    cycles = [c[0] for c in controller.log.cycles]
    return cycles == list(range(controller.cycle))
