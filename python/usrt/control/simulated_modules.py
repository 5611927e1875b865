"""Simulated actuation modules are plugins, found the way python-can finds its interfaces:
by entry point. usrt imports none of them; a package registers one in the group
``usrt.simulated_modules`` (``firmware_sim`` does, in pyproject.toml)::

    [project.entry-points."usrt.simulated_modules"]
    firmware_sim = "firmware_sim.in_process:InProcessModule"

The entry point is a factory ``factory(module, setpoints, config, **options)`` -- the
ActuationModule, its cycle-rate Setpoints, the master's python-can config (the factory
opens its own bus on that channel) and plugin options such as injected faults -- raising
:class:`usrt.InputError` for options it refuses. What it returns is stepped by
:class:`~usrt.control.streaming.StreamRun` and the runners through:

``master_bus(bus, clock)``
    the bus the controller is to send on: ``bus`` itself, or a wrapper that injects
    faults into the master's sends (``clock()``: controller time);
``serving()``
    a context manager that answers the bring-up's SDO transfers (and the end of run's)
    while it lasts;
``start(realtime)``
    once before the cycles; ``realtime``: they run on the wall clock (else lockstep);
``poll()``, ``advance(dt)``
    one cycle of the module after each of the controller's: read the bus, run dt s;
``on_cycle(controller)``
    called after each of the controller's cycles;
``after_run(fault, period, settle_s)``
    once the cycles are over (``fault``: whether the run was quick-stopped);
``plant``
    None, or the tail behind the drives: ``header()`` and ``rows(t_offset)`` of plant.csv;
``close()``
    the module's end: its bus shut down.
"""

import sys
from importlib.metadata import entry_points

from usrt.errors import InputError

GROUP = "usrt.simulated_modules"


def installed():
    """name -> entry point, of every simulated module installed."""
    if sys.version_info >= (3, 10):
        found = entry_points(group=GROUP)
    else:
        found = entry_points().get(GROUP, [])
    return {ep.name: ep for ep in found}


def load(name=None):
    """The factory of the simulated module ``name`` (default: the only one installed).

    :raises InputError: naming what is installed when it is not there (or, without a
        name, when several are).
    """
    found = installed()
    names = ", ".join(sorted(found)) or "none"
    if name is None:
        if len(found) != 1:
            raise InputError(f"--sim needs one simulated module installed (entry point group {GROUP!r}); "
                             f"installed: {names}")
        name = next(iter(found))
    if name not in found:
        raise InputError(f"no simulated module {name!r} in entry point group {GROUP!r}; installed: {names}")
    return found[name].load()
