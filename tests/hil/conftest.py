"""Hardware-in-the-loop fixtures: the controller and the simulated module on one python-can
virtual bus (a fresh channel per test), as ``usrt-run --can --sim`` runs them; and one
simulated drive served on the wall clock, for stock masters."""

import itertools
import os
import threading

import can
import canopen
import pytest

from firmware_sim import FaultPlan, SimulatedModule
from usrt.control import ActuationModule
from usrt.control.cia402 import EDS
from usrt.control.streaming import StreamRun

from hil_rig import BusEar, patient_module, smooth_move


@pytest.fixture
def make_run():
    """make_run(setpoints=None, faults=None, module=None, **StreamRun options) -> StreamRun
    on its own virtual channel (default setpoints: smooth_move), its cycles kept in memory
    for the checks; ``run.ear`` (a hil_rig.BusEar, on the virtual bus) hears the channel."""
    made = []
    count = itertools.count()

    def make(setpoints=None, faults=None, module=None, interface="virtual", channel=None, **kw):
        module = module or ActuationModule().validate()
        setpoints = setpoints if setpoints is not None else smooth_move(module)
        channel = channel or f"usrt-test-{os.getpid()}-{id(made)}-{next(count)}"
        kw.setdefault("keep_log", True)
        run = StreamRun(module, setpoints, {"interface": interface, "channel": channel}, sim=True,
                        faults=faults or FaultPlan(), **kw)
        run.ear = BusEar(channel) if interface == "virtual" else None
        made.append(run)
        return run

    yield make
    for run in made:
        run.close()
        if run.ear is not None:
            run.ear.close()


@pytest.fixture
def channel_pair():
    """Two buses on one fresh virtual channel: the master's and the device's."""
    channel = f"usrt-test-{os.getpid()}-pair-{next(_pairs)}"
    buses = can.Bus(interface="virtual", channel=channel), can.Bus(interface="virtual", channel=channel)
    yield buses
    for bus in buses:
        bus.shutdown()


_pairs = itertools.count()


@pytest.fixture
def served_module(channel_pair):
    """A simulated drive, node 1, on the wall clock in its own thread, and the master's bus."""
    master, device = channel_pair
    sim = SimulatedModule(device, [1])
    stop = threading.Event()
    thread = threading.Thread(target=sim.serve_forever, args=(stop,), daemon=True)
    thread.start()
    yield sim, master
    stop.set()
    thread.join()
    sim.shutdown()


@pytest.fixture
def stock_master(served_module):
    """canopen's own master, a stock BaseNode402 for node 1 on ``served_module``: (sim,
    node, network). Its waits are from a patient module's SDO settings (hil_rig), as the
    project's own bring-up takes them (canopen's defaults, 0.3 s an SDO and 0.4 s a state, are shorter
    than a busy machine may keep the drive's thread waiting): an SDO exchange with its
    retries, a state change two of them (the controlword written, the statusword read),
    the way to OPERATION ENABLED four."""
    sim, bus = served_module
    network = canopen.Network(bus)
    network.notifier = can.Notifier(bus, network.listeners, 0.01)
    node = canopen.BaseNode402(1, EDS)
    network.add_node(node)
    settings = patient_module().can
    node.sdo.RESPONSE_TIMEOUT, node.sdo.MAX_RETRIES = settings.sdo_timeout_s, settings.sdo_retries
    exchange = settings.sdo_timeout_s * (settings.sdo_retries + 1)
    node.TIMEOUT_SWITCH_STATE_SINGLE = node.TIMEOUT_SWITCH_OP_MODE = 2 * exchange
    node.TIMEOUT_SWITCH_STATE_FINAL = 4 * node.TIMEOUT_SWITCH_STATE_SINGLE
    try:
        yield sim, node, network
    finally:
        network.sync.stop()
        network.notifier.stop()
        network.disconnect()
