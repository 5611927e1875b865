"""The simulated module in the master's own process, as ``usrt-run --can --sim`` runs it:
the plugin usrt finds through the ``usrt.simulated_modules`` entry point (see
:mod:`usrt.control.simulated_modules` for what it provides).

Its drives sit on a second bus object on the master's channel; each cable loads its
motor with the planned tension (the torque the feed-forward cancels), or with a plant
the tail itself does. Faults are injected into the drives and, for send errors, into the
master's bus.
"""

from firmware_sim.faults import FaultPlan, FaultyBus
from firmware_sim.loads import TorqueProfile
from firmware_sim.module import SimulatedModule
from firmware_sim.tail_plant import TailPlant
from usrt.control.can_bus import open_bus
from usrt.errors import InputError


class InProcessModule:
    """``faults``: a FaultPlan, or fault specs (``usrt-run --sim-fault``) with ``seed``;
    ``loads``: cable loads by node id (default: the planned tensions); ``motor_model``:
    MotorModel, one or by node id; ``plant``: TailPlant arguments (``tail`` and any of
    stiffness, damping, rtol, atol) to load the drives with the tail itself.

    :raises InputError: for a fault spec it cannot read or a bus it cannot open.
    """

    def __init__(self, module, setpoints, config, faults=None, seed=0, loads=None, motor_model=None, plant=None):
        if faults is None or isinstance(faults, FaultPlan):
            self.faults = faults or FaultPlan(seed=seed)
        else:
            self.faults = FaultPlan(seed=seed)
            for spec in faults:
                self.faults.add(spec)
        nodes = sorted({m.node_id for m in module.motors})
        for node in sorted(set(self.faults.drives) - set(nodes)):
            raise InputError(f"--sim-fault: node {node} is not a drive of the module (nodes "
                             f"{', '.join(map(str, nodes))})")
        axes = {n: max(m.axis for m in module.motors if m.node_id == n) for n in nodes}
        self.bus = open_bus(config)
        self.module = self.plant = None
        try:
            self.module = SimulatedModule(self.bus, nodes, motor=motor_model, loads=loads, faults=self.faults,
                                          axes=axes)
            t = setpoints.t - setpoints.t[0]
            self.loads = loads if loads is not None else {
                self.module.key(m.node_id, m.axis): TorqueProfile(t, -setpoints.torque[:, i], t_offset=float("inf"))
                for i, m in enumerate(module.motors)}
            for key, load in self.loads.items():
                self.module.drives[key].load = load
            if plant is not None:
                self.plant = TailPlant(self.module, module, **plant)
                self.loads = {}  # the plant's tensions load the drives
        except BaseException:
            self.close()
            raise
        self._stepped = self.plant if self.plant is not None else self.module
        self._t_offset = None  # the planned tensions' offset, as last set

    @property
    def drives(self):
        return self.module.drives

    def drive(self, node, axis=1):
        return self.module.drive(node, axis)

    def states(self):
        """The CiA 402 state of each drive, by node id."""
        return self.module.states()

    def master_bus(self, bus, clock):
        f = self.faults
        return bus if f.master_send_errors_at is None else \
            FaultyBus(bus, clock, f.master_send_errors_at, f.master_send_errors)

    def serving(self):
        return self.module.serving()

    def start(self, realtime):
        """Wall-clock cycles: the drives time the SYNC by the bus, as real ones do."""
        if realtime:
            self.module.time_by_bus()

    def poll(self, timeout=0.0):
        self._stepped.poll(timeout)

    def advance(self, dt):
        self._stepped.advance(dt)

    def on_cycle(self, controller):
        """Sample k is sent at cycle stream_start + k and reached one period later: the
        planned tensions are lined up with it."""
        start = controller.stream_reached()
        if start is not None and start != self._t_offset:
            self._t_offset = start
            for load in self.loads.values():
                if isinstance(load, TorqueProfile):
                    load.t_offset = start

    def after_run(self, fault, period, settle_s=1.0):
        """The frames of the last cycle read; after a quick stop the plant goes on for
        ``settle_s`` with the drives braked, to show where the tail comes to rest."""
        self.module.poll()
        if self.plant is not None and fault:
            for _ in range(round(settle_s / period)):
                self.plant.advance(period)

    def close(self):
        if self.module is not None:
            self.module.shutdown()
        self.bus.shutdown()
