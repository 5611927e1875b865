"""One CAN run of the actuation module, as ``usrt-run --can`` makes it: the master's bus
and Controller, optionally a simulated module in-process on the same channel (a plugin:
:mod:`usrt.control.simulated_modules`), bring-up, the cycles, and the logs written
however the run ends.

From the bring-up to the last file, SIGINT and SIGTERM quick-stop the module (or end the
bring-up with every drive quick-stopped by SDO) and are held until the logs are written;
then they take their usual effect (KeyboardInterrupt, the end of the process) -- unless
an outer :class:`~usrt.control.interrupts.StopOnSignals` holds them longer, as
``usrt-run`` does to write its summary and exit with 128 + the signal's number."""

from usrt.atomic_files import write_csv
from usrt.control import simulated_modules
from usrt.control.can_bus import open_bus
from usrt.control.controller import Controller
from usrt.control.interrupts import StopOnSignals
from usrt.control.runners import run_lockstep, run_realtime


class StreamRun:
    """:raises InputError: (from the constructor) for a bus that cannot be opened, a bus
    load above the limit, setpoints that do not fit the PDOs, or simulator options the
    simulated module refuses; nothing has been sent."""

    def __init__(self, module, setpoints, config, sim=False, keep_log=False, **sim_options):
        """``config``: python-can's, as :func:`usrt.control.can_bus.bus_config` makes it (its
        ``bitrate`` is the bus-load check's); ``sim``: True for the simulated module
        installed (or its entry point's name), started in this process with
        ``sim_options`` -- for firmware_sim's: ``faults`` (a FaultPlan, or fault specs
        with ``seed``), ``loads`` (cable loads by node id; default the planned
        tensions), ``motor_model``, ``plant`` (TailPlant arguments: the tail itself
        behind the drives); ``keep_log``: keep every cycle in memory too
        (``controller.log.cycles``)."""
        if sim_options and not sim:
            raise TypeError(f"{', '.join(sim_options)}: options of the simulated module, given without sim")
        self.module, self.setpoints = module, setpoints
        self.bus = open_bus(config)
        self.sim = None
        self.brought_up = False
        try:
            bus = self.bus
            if sim:
                factory = simulated_modules.load(None if sim is True else sim)
                self.sim = factory(module, setpoints, config, **sim_options)
                bus = self.sim.master_bus(bus, lambda: self.controller.clock())
            self.controller = Controller(module, bus, setpoints, bitrate=config.get("bitrate"), keep_log=keep_log)
        except BaseException:
            self.close()
            raise

    @property
    def plant(self):
        """The tail behind the simulated drives, None without one."""
        return None if self.sim is None else self.sim.plant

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
        c, sim = self.controller, self.sim
        hooks = [h for h in (sim.on_cycle if sim is not None else None, on_cycle) if h is not None]

        def after_cycle(controller):
            for hook in hooks:
                hook(controller)

        with StopOnSignals(c):
            try:
                if log_path is not None:
                    c.log.open(log_path)
                if not self.brought_up:
                    self.bring_up()
                runner = run_realtime if realtime else run_lockstep
                try:
                    report = runner(c, sim, on_cycle=after_cycle)
                finally:
                    c.shutdown()
                if sim is not None:
                    sim.after_run(report.fault is not None, c.period, settle_s)
                return report
            finally:
                c.log.close()
                if plant_path is not None and self.plant is not None:
                    write_csv(plant_path, self.plant.header(), self.plant.rows(self.stream_reached()))

    def stream_reached(self):
        """Module time at which the first streamed sample was reached (None before)."""
        return self.controller.stream_reached()

    def close(self):
        if self.sim is not None:
            self.sim.close()
        self.bus.shutdown()
