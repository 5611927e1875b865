"""One CAN run of the actuation module, as ``usrt-run --can`` makes it: the master's bus
and Controller, optionally the simulated module in-process on the same bus (its cable
loads the planned tensions, or with a plant the tail itself), bring-up, the cycles, and
the logs written however the run ends.

From the bring-up to the last file, SIGINT and SIGTERM quick-stop the module (or end the
bring-up with every drive quick-stopped by SDO) and are held until the logs are written;
then they take their usual effect (KeyboardInterrupt, the end of the process) -- unless
an outer :class:`~usrt.control.interrupts.StopOnSignals` holds them longer, as
``usrt-run`` does to write its summary and exit with 128 + the signal's number."""

from firmware_sim.faults import FaultyBus
from firmware_sim.loads import TorqueProfile
from firmware_sim.module import SimulatedModule
from firmware_sim.tail_plant import TailPlant
from usrt.atomic_files import write_csv
from usrt.control.can_bus import open_bus
from usrt.control.controller import Controller
from usrt.control.interrupts import StopOnSignals
from usrt.control.runners import run_lockstep, run_realtime


class StreamRun:
    """:raises InputError: (from the constructor) for a bus that cannot be opened, a bus
    load above the limit or setpoints that do not fit the PDOs; nothing has been sent."""

    def __init__(self, module, setpoints, config, sim=False, faults=None, motor_model=None, loads=None, plant=None,
                 keep_log=False):
        """``config``: python-can's, as :func:`usrt.control.can_bus.bus_config` makes it (its
        ``bitrate`` is the bus-load check's); ``loads``: the simulated drives' cable loads
        by node id (default: the planned tensions); ``motor_model``:
        firmware_sim.MotorModel, one or by node id; ``plant``: a dict of
        firmware_sim.TailPlant arguments (``tail`` and any of stiffness, damping, rtol,
        atol) to load the drives with the tail itself instead; ``keep_log``: keep every
        cycle in memory too (``controller.log.cycles``)."""
        self.module, self.setpoints = module, setpoints
        self.bus = open_bus(config)
        self.sim_bus = self.sim = self.plant = None
        self.brought_up = False
        try:
            bus = self.bus
            if faults is not None and faults.master_send_errors_at is not None:
                bus = FaultyBus(bus, lambda: self.controller.clock(), faults.master_send_errors_at,
                                faults.master_send_errors)
            self.controller = Controller(module, bus, setpoints, bitrate=config.get("bitrate"), keep_log=keep_log)
            if sim:
                self._start_sim(config, faults, motor_model, loads)
                if plant is not None:
                    self.plant = TailPlant(self.sim, module, **plant)
                    self.loads = {}  # the plant's tensions load the drives
        except BaseException:
            self.close()
            raise

    def _start_sim(self, config, faults, motor_model, loads):
        self.sim_bus = open_bus(config)
        t = self.setpoints.t - self.setpoints.t[0]
        # each cable pulls with its planned tension: the torque the feed-forward cancels
        self.loads = loads if loads is not None else {
            m.node_id: TorqueProfile(t, -self.setpoints.torque[:, i], t_offset=float("inf"))
            for i, m in enumerate(self.module.motors)}
        self.sim = SimulatedModule(self.sim_bus, [m.node_id for m in self.module.motors], motor=motor_model,
                                   loads=self.loads, faults=faults)

    def _align_loads(self, controller):
        """Sample k is sent at cycle stream_start + k and reached one period later."""
        if controller.stream_start_cycle is not None and self.sim is not None:
            start = self.stream_reached()
            for load in self.loads.values():
                if isinstance(load, TorqueProfile) and load.t_offset != start:
                    load.t_offset = start

    def bring_up(self):
        """:raises BringUpError: when a drive does not come up; :raises Interrupted: on
        SIGINT or SIGTERM (every drive quick-stopped by SDO)."""
        with StopOnSignals(self.controller):
            if self.sim is not None:
                with self.sim.serving():
                    self.controller.bring_up()
            else:
                self.controller.bring_up()
        self.brought_up = True
        return self

    def run(self, realtime=False, log_path=None, plant_path=None, settle_s=1.0, on_cycle=None):
        """Bring up (unless done), run the cycles, stream the log into ``log_path`` (see
        :mod:`usrt.control.cycle_log`) and write, with a plant, ``plant_path``, on every
        way out. After a quick stop the plant goes on for ``settle_s`` with the drives
        holding, to show where the tail comes to rest. ``on_cycle(controller)`` is called
        after each cycle.

        :raises BringUpError: when a drive does not come up; :raises Interrupted: on
            SIGINT or SIGTERM during the bring-up. A signal during the cycles ends them
            with ``report.fault`` an Interrupted.
        """
        stepped = self.plant if self.plant is not None else self.sim
        log = self.controller.log
        with StopOnSignals(self.controller):
            try:
                if log_path is not None:
                    log.open(log_path)
                if not self.brought_up:
                    self.bring_up()
                runner = run_realtime if realtime else run_lockstep
                def after_cycle(controller):
                    self._align_loads(controller)
                    if on_cycle is not None:
                        on_cycle(controller)

                try:
                    report = runner(self.controller, stepped, on_cycle=after_cycle)
                finally:
                    self.controller.shutdown()
                if self.sim is not None:
                    self.sim.poll()
                if self.plant is not None and report.fault is not None:
                    for _ in range(round(settle_s / self.controller.period)):
                        self.plant.advance(self.controller.period)
                return report
            finally:
                log.close()
                if plant_path is not None and self.plant is not None:
                    write_csv(plant_path, self.plant.header(), self.plant.rows(self.stream_reached()))

    def stream_reached(self):
        """Module time at which the first streamed sample was reached (None before)."""
        c = self.controller
        return None if c.stream_start_cycle is None else (c.stream_start_cycle + 1) * c.period

    def close(self):
        if self.sim is not None:
            self.sim.shutdown()
        for bus in (self.sim_bus, self.bus):
            if bus is not None:
                bus.shutdown()
