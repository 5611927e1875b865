"""Helpers of the hardware-in-the-loop tests: trajectories to stream, fault plans, checks."""

import os

import can
import numpy as np
import pytest

import usrt
from firmware_sim import FaultPlan
from usrt.control.cia402 import CONTROLWORD, DE_ENERGISED

from helpers import sweep_q

VCAN0 = os.path.exists("/sys/class/net/vcan0")
needs_vcan0 = pytest.mark.skipif(not VCAN0, reason="no vcan0 (ip link add dev vcan0 type vcan && "
                                                   "ip link set up vcan0); this kernel may have no CAN support")

STATE_AFTER_STOP = ("SWITCH ON DISABLED", "FAULT")
NMT_PRE_OPERATIONAL = bytes([0x80, 0])


def solved_sweep(module):
    """The reference sweep solved by the static model, as setpoints at the cycle rate."""
    tail = usrt.Tail(usrt.Parameters())
    t, q = sweep_q()
    delta = np.array([tail.cable_displacements(x) for x in q])
    sol = tail.static_trajectory(delta)
    assert sol.converged.all()
    return module.setpoints(*module.resample(t, delta, sol.T, sol.pairs))


def smooth_move(module, seconds=1.0, amplitude=0.004, tension=2.0):
    """Every cable out and back by ``amplitude`` m (1 - cos), all six taut at ``tension`` N."""
    t = np.linspace(0.0, seconds, 101)
    delta = np.zeros((len(t), 3, 2))
    delta[:] = (0.5 * amplitude * (1 - np.cos(2 * np.pi * t / seconds)))[:, None, None]
    T = np.full_like(delta, tension)
    pairs = np.full((len(t), 2), 123)  # all six taut: no slack margins
    return module.setpoints(*module.resample(t, delta, T, pairs))


def faults(*specs, seed=0):
    plan = FaultPlan(seed=seed)
    for spec in specs:
        plan.add(spec)
    return plan


def log_is_complete(controller):
    """One entry per cycle, in order, up to the last cycle stepped."""
    cycles = [c[0] for c in controller.log.cycles]
    return cycles == list(range(controller.cycle))


class BusEar:
    """A node on the run's channel that only listens, for what the bus carried last: per
    node the last controlword it was sent (in its RPDO, or written by SDO), and the last
    NMT command."""

    def __init__(self, channel):
        self.bus = can.Bus(interface="virtual", channel=channel)
        self.controlword, self.nmt = {}, None

    def hear(self):
        """Read what the bus carried since the last call; returns self."""
        while (m := self.bus.recv(0)) is not None:
            cob, data = m.arbitration_id, bytes(m.data)
            if cob == 0:
                self.nmt = data
            elif 0x201 <= cob <= 0x27F:  # RPDO1: the controlword first (the controller's mapping)
                self.controlword[cob - 0x200] = int.from_bytes(data[:2], "little")
            elif 0x601 <= cob <= 0x67F and data[0] & 0xE3 == 0x23 and (data[2] << 8 | data[1], data[3]) == CONTROLWORD:
                self.controlword[cob - 0x600] = int.from_bytes(data[4:6], "little")  # an expedited SDO download
        return self

    def close(self):
        self.bus.shutdown()


def assert_left_de_energised(run, nodes=None):
    """Every drive, by its own state in firmware_sim, has its power stage off and its brake
    on (SWITCH ON DISABLED, or FAULT); the last controlword each was sent is Disable
    Voltage, and the last NMT command put every node in PRE-OPERATIONAL."""
    for node, d in run.sim.drives.items():
        assert d.sm.state in DE_ENERGISED and not d.energised, (node, d.sm.state)
        assert d.tau == 0.0 and d.omega == 0.0
        assert d.node.nmt.state == "PRE-OPERATIONAL"
    ear = run.ear.hear()
    nodes = sorted(run.sim.drives) if nodes is None else nodes
    assert {n: ear.controlword.get(n) for n in nodes} == {n: 0x0000 for n in nodes}
    assert ear.nmt == NMT_PRE_OPERATIONAL
