"""Helpers of the hardware-in-the-loop tests: trajectories to stream, fault plans, checks."""

import os
import time

import can
import numpy as np
import pytest

import usrt
from firmware_sim import FaultPlan
from usrt.control import ActuationModule, Phase
from usrt.control.cia402 import AXIS_OFFSET, CONTROLWORD, DE_ENERGISED

from helpers import sweep_q

VCAN0 = os.path.exists("/sys/class/net/vcan0")
needs_vcan0 = pytest.mark.skipif(not VCAN0, reason="no vcan0 (ip link add dev vcan0 type vcan && "
                                                   "ip link set up vcan0); this kernel may have no CAN support")

STATE_AFTER_STOP = ("SWITCH ON DISABLED", "FAULT")
NMT_PRE_OPERATIONAL = bytes([0x80, 0])


# a bring-up SDO's wait for a test of what the bring-up does, not of how fast the drives'
# thread answers: 4x the default 0.5 s, for a shared host that holds a thread for seconds
PATIENT_SDO_TIMEOUT_S = 2.0


def patient_module():
    """The default module, its bring-up SDOs waiting PATIENT_SDO_TIMEOUT_S an answer."""
    module = ActuationModule().validate()
    module.can.sdo_timeout_s = PATIENT_SDO_TIMEOUT_S
    return module


def await_sync_lock(drive, timeout=10.0):
    """Wait until a simulated drive served on the wall clock has a window of SYNCs at its
    period in (its lock, without which CSP does not enable: a stock master's enable is then
    refused, and asked again only after the master's state timeout); whether it has."""
    deadline = time.monotonic() + timeout
    while not drive.sm.synchronised and time.monotonic() < deadline:
        time.sleep(0.01)
    return drive.sm.synchronised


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


def enabled_by_an_earlier_master(run):
    """Bring the drives to OPERATION ENABLED and leave them so, as a master that crashed."""
    run.bring_up()
    first = run.controller
    while first.phase is Phase.ENABLE:
        first.step()
        run.sim.poll()
        run.sim.advance(first.period)
    assert set(run.sim.states().values()) == {"OPERATION ENABLED"}


def at_stream_cycle(k, then):
    """on_cycle: ``then(controller)`` once, at the ``k``-th cycle of the stream."""
    done = []

    def on_cycle(c):
        if not done and c.phase is Phase.STREAM and c.cycle - c.phase_start >= k:
            done.append(c.cycle)
            then(c)
    on_cycle.at = done
    return on_cycle


def log_is_complete(controller):
    """One entry per cycle, in order, up to the last cycle stepped."""
    cycles = [c[0] for c in controller.log.cycles]
    return cycles == list(range(controller.cycle))


class BusEar:
    """A node on the run's channel that only listens, for what the bus carried last: per
    drive, (node, axis), the last controlword it was sent (in its RPDO -- RPDO k for axis
    k, the controlword first -- or written by SDO), and the last NMT command."""

    def __init__(self, channel):
        self.bus = can.Bus(interface="virtual", channel=channel)
        self.controlword, self.nmt = {}, None

    def hear(self):
        """Read what the bus carried since the last call; returns self."""
        while (m := self.bus.recv(0)) is not None:
            cob, data = m.arbitration_id, bytes(m.data)
            if cob == 0:
                self.nmt = data
            elif 0x200 <= cob < 0x600 and cob & 0x7F and cob & 0x80 == 0:  # RPDO 1..4
                self.controlword[cob & 0x7F, (cob >> 8) - 1] = int.from_bytes(data[:2], "little")
            elif 0x601 <= cob <= 0x67F and data[0] & 0xE3 == 0x23 and data[3] == CONTROLWORD[1]:
                index = data[2] << 8 | data[1]  # an expedited SDO download to an axis's controlword
                if index >= CONTROLWORD[0] and (index - CONTROLWORD[0]) % AXIS_OFFSET == 0:
                    self.controlword[cob - 0x600, 1 + (index - CONTROLWORD[0]) // AXIS_OFFSET] = \
                        int.from_bytes(data[4:6], "little")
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
    drives = [(d.id, d.axis) for d in run.sim.drives.values() if nodes is None or d.id in nodes]
    assert {k: ear.controlword.get(k) for k in drives} == {k: 0x0000 for k in drives}
    assert ear.nmt == NMT_PRE_OPERATIONAL
