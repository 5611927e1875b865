"""Hardware-in-the-loop fixtures: the controller and the simulated module on one python-can
virtual bus (a fresh channel per test), as ``usrt-run --can --sim`` runs them; and one
simulated drive served on the wall clock, for stock masters."""

import itertools
import os
import threading

import can
import pytest

from firmware_sim import FaultPlan, SimulatedModule
from usrt.control import ActuationModule
from usrt.control.streaming import StreamRun

from hil_rig import BusEar, smooth_move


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

