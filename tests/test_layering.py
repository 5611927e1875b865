"""The control layer's layering: usrt never imports firmware_sim (it depends on usrt), the
drive's EDS and the CiA 402 profile live in usrt.control, and --sim finds the simulated
module through its entry point."""

import ast
import os
import subprocess
import sys

import numpy as np
import pytest

import usrt
from usrt.control import ActuationModule, cia402, simulated_modules
from usrt.control.streaming import StreamRun
from usrt.errors import InputError

from helpers import ROOT

PACKAGE = os.path.dirname(usrt.__file__)


def imported_modules(path):
    with open(path) as f:
        tree = ast.parse(f.read(), path)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            yield node.module


def test_usrt_imports_no_simulator():
    sources = [os.path.join(d, f) for d, _, files in os.walk(os.path.join(ROOT, "python", "usrt")) for f in files
               if f.endswith(".py")]
    assert len(sources) > 15
    offending = {(os.path.relpath(p, ROOT), m) for p in sources for m in imported_modules(p)
                 if m.split(".")[0] == "firmware_sim"}
    assert offending == set()
    # and at run time: the whole CAN path loaded, no simulator module comes with it
    code = ("import sys, usrt, usrt.cli, usrt.control.streaming, usrt.control.simulated_modules; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'firmware_sim'))")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout.strip() == "[]"


def test_the_simulator_depends_on_usrt():
    modules = {m for f in os.listdir(os.path.join(ROOT, "firmware_sim")) if f.endswith(".py")
               for m in imported_modules(os.path.join(ROOT, "firmware_sim", f))}
    assert "usrt.control.cia402" in modules


def test_the_eds_and_the_profile_are_the_products():
    assert os.path.dirname(cia402.EDS) == os.path.join(PACKAGE, "control") and os.path.isfile(cia402.EDS)
    assert not os.path.exists(os.path.join(ROOT, "firmware_sim", "usrt_drive.eds"))
    import canopen

    od = canopen.import_od(cia402.EDS, 1)
    assert od[0x1000].default & 0xFFFF == cia402.DEVICE_PROFILE
    for index, sub in (cia402.CONTROLWORD, cia402.STATUSWORD, cia402.TARGET_POSITION, cia402.POSITION_ACTUAL,
                       cia402.TORQUE_OFFSET, cia402.TORQUE_ACTUAL):
        assert od[index].pdo_mappable


def test_firmware_sim_is_installed_as_an_entry_point():
    found = simulated_modules.installed()
    assert "firmware_sim" in found
    from firmware_sim.in_process import InProcessModule

    assert simulated_modules.load("firmware_sim") is InProcessModule
    with pytest.raises(InputError, match="no simulated module 'hardware' in entry point group "
                                         "'usrt.simulated_modules'; installed: .*firmware_sim"):
        simulated_modules.load("hardware")


def test_stream_run_starts_whatever_the_entry_point_names(monkeypatch):
    """A stand-in registered in the group: StreamRun builds it with the run's module,
    setpoints, config and options, and steps what it returns."""
    made = []

    class StandIn:
        plant = None

        def __init__(self, module, setpoints, config, **options):
            made.append((module, setpoints, config, options))

        def master_bus(self, bus, clock):
            return bus

        def close(self):
            made.append("closed")

    class EntryPoint:
        name = "stand-in"

        def load(self):
            return StandIn

    monkeypatch.setattr(simulated_modules, "installed", lambda: {"stand-in": EntryPoint()})
    module = ActuationModule().validate()
    t = np.linspace(0.0, 0.1, 11)
    sp = module.setpoints(t, np.zeros((11, 3, 2)), np.zeros((11, 3, 2)), [((1, 2, 3), (1, 2, 3))] * 11)
    config = {"interface": "virtual", "channel": f"usrt-layering-{os.getpid()}"}
    run = StreamRun(module, sp, config, sim=True, speed="fast")
    try:
        assert made == [(module, sp, config, {"speed": "fast"})]
        assert isinstance(run.sim, StandIn) and run.plant is None
    finally:
        run.close()
    assert made[-1] == "closed"
    with pytest.raises(TypeError, match="speed: options of the simulated module, given without sim"):
        StreamRun(module, sp, config, speed="fast")
