"""One CAN run of the actuation module, as ``usrt-run --can`` makes it: the master's bus
and Controller, optionally a simulated module in-process on the same channel (a plugin:
:mod:`usrt.control.simulated_modules`), bring-up, the cycles, and the logs written
however the run ends.

From the bring-up to the last file, SIGINT, SIGTERM, SIGHUP and SIGQUIT
(:data:`~usrt.control.interrupts.SIGNALS`) quick-stop the module (or end the
bring-up with every drive stopped and disabled by SDO) and are held until the logs are written;
then they take their usual effect (KeyboardInterrupt, the end of the process) -- unless
an outer :class:`~usrt.control.interrupts.StopOnSignals` holds them longer, as
``usrt-run`` does to write its summary and exit with 128 + the signal's number."""

import csv

from usrt.atomic_files import atomic_open
from usrt.control import simulated_modules
from usrt.control.can_bus import open_bus
from usrt.control.can_trace import TracingBus
from usrt.control.controller import Controller
from usrt.control.interrupts import StopOnSignals
from usrt.control.runners import run_lockstep, run_realtime
from usrt.control.scheduling import check_realtime
from usrt.csv_table import write_preamble
from usrt.errors import InputError


class StreamRun:
    """:raises InputError: (from the constructor) for a bus that cannot be opened, a bus
    load above the limit, setpoints that do not fit the PDOs, simulator options the
    simulated module refuses, or a SCHED_FIFO priority or CPU affinity this process may
    not have; nothing has been sent."""

    def __init__(self, module, setpoints, config, sim=False, keep_log=False, rt_priority=None, rt_cpus=None,
                 tracing=False, feedback=None, **sim_options):
        """``config``: python-can's, as :func:`usrt.control.can_bus.bus_config` makes it (its
        ``bitrate`` is the bus-load check's); ``sim``: True for the simulated module
        installed (or its entry point's name), started in this process with
        ``sim_options`` -- for firmware_sim's: ``faults`` (a FaultPlan, or fault specs
        with ``seed``), ``loads`` (cable loads by node id; default the planned
        tensions), ``motor_model``, ``plant`` (TailPlant arguments: the tail itself
        behind the drives); ``keep_log``: keep every cycle in memory too
        (``controller.log.cycles``); ``rt_priority``, ``rt_cpus``: SCHED_FIFO priority
        and CPU affinity of a real-time run's cycles; ``tracing``: the master's bus can
        record a trace (:meth:`run`'s ``trace_path``); ``feedback``: a
        :class:`~usrt.control.shape_feedback.ShapeFeedback` correcting the stream (None:
        open loop)."""
        if sim_options and not sim:
            raise TypeError(f"{', '.join(sim_options)}: options of the simulated module, given without sim")
        # an unvalidated module has no node ids yet (0: its place in the list)
        module.validate(max((m.segment for m in module.motors), default=1))
        self.module, self.setpoints, self.config = module, setpoints, config
        check_realtime(rt_priority, rt_cpus)
        self.rt_priority, self.rt_cpus = rt_priority, rt_cpus
        self.bus = open_bus(config)
        self.sim = None
        self.brought_up = False
        self.tracer = None
        try:
            if tracing:
                self.tracer = TracingBus(self.bus)
            bus = self.tracer or self.bus
            if sim:
                factory = simulated_modules.load(None if sim is True else sim)
                self.sim = factory(module, setpoints, config, **sim_options)
                bus = self.sim.master_bus(bus, lambda: self.controller.clock())
            self.controller = Controller(module, bus, setpoints, bitrate=config.get("bitrate"), keep_log=keep_log,
                                         feedback=feedback)
        except BaseException:
            self.close()
            raise

    @property
    def plant(self):
        """The tail behind the simulated drives, None without one."""
        return None if self.sim is None else self.sim.plant

    def bring_up(self):
        """:raises BringUpError: when a drive does not come up; :raises Interrupted: on
        a stop signal (every drive stopped and disabled by SDO)."""
        with StopOnSignals(self.controller):
            if self.sim is not None:
                with self.sim.serving():
                    self.controller.bring_up()
            else:
                self.controller.bring_up()
        self.brought_up = True
        return self

    def run(self, realtime=None, log_path=None, plant_path=None, settle_s=1.0, on_cycle=None, trace_path=None,
            comments=()):
        """Bring up (unless done), run the cycles -- ``realtime``: on the wall clock; else
        lockstep, the simulated module's time the clock (default: lockstep with a simulated
        module, real time without) -- stream the log into ``log_path`` (see
        :mod:`usrt.control.cycle_log`) and write, with a plant, ``plant_path``
        (:func:`write_plant_csv`), on every way out, both after the ``#`` lines
        ``comments`` (the run's: :func:`usrt.csv_table.run_comments`), and with ``trace_path`` (``tracing`` given) every frame from the
        bring-up on into that trace (:mod:`usrt.control.can_trace`); then every drive is
        confirmed de-energised (:meth:`finish`). After a
        quick stop the plant goes on for ``settle_s`` with the drives braked, to show
        where the tail comes to rest. ``on_cycle(controller)`` is called
        after each cycle.

        :raises InputError: for lockstep without the simulated module in this process
            (nothing else paces the cycles: the SYNCs would come as fast as the loop runs);
            nothing is sent (by this call: after :meth:`bring_up` the drives are as it left them).
        :raises BringUpError: when a drive does not come up; :raises Interrupted: on
            a stop signal during the bring-up. A signal during the cycles ends them
            with ``report.fault`` an Interrupted.
        :raises TraceNotWritten: (an OSError, naming the trace) when the trace could not be
            written, once the run has ended, the drives secured and the log and plant.csv
            written.
        """
        c, sim = self.controller, self.sim
        if realtime is None:
            realtime = sim is None
        if not realtime and sim is None:
            raise InputError("realtime=False: a lockstep run is paced by the simulated module in this process (sim), "
                             "and this run has none: on drives of their own the SYNCs would come as fast as the loop "
                             "runs; run it in real time (realtime=True); " +
                             ("nothing was sent" if not self.brought_up else
                              "nothing was sent since the bring-up: the drives are as bring_up() left them"))
        hooks = [h for h in (sim.on_cycle if sim is not None else None, on_cycle) if h is not None]

        def after_cycle(controller):
            for hook in hooks:
                hook(controller)

        with StopOnSignals(c):
            try:
                if log_path is not None:
                    c.log.open(log_path, comments)
                if trace_path is not None:
                    if self.tracer is None:
                        raise TypeError("trace_path: the StreamRun was made without tracing")
                    self.tracer.start(trace_path)
                if not self.brought_up:
                    self.bring_up()
                if sim is not None:
                    sim.start(realtime)
                try:
                    if realtime:
                        report = run_realtime(c, sim, after_cycle, priority=self.rt_priority, cpus=self.rt_cpus,
                                              wired=self.config.get("interface") != "virtual")
                    else:
                        report = run_lockstep(c, sim, after_cycle)
                finally:
                    self.finish()
                report.fault = c.fault  # a drive that did not confirm it is disabled fails the run
                if sim is not None:
                    sim.after_run(report.fault is not None, c.period, settle_s)
                return report
            finally:
                try:
                    c.log.close()
                    if plant_path is not None and self.plant is not None:
                        write_plant_csv(plant_path, self.plant, self.stream_reached(), comments)
                finally:
                    if self.tracer is not None:  # last: a trace that could not be written raises with the rest written
                        self.tracer.stop()

    def finish(self):
        """The controller's end of the cycles (:meth:`Controller.finish`), the simulated
        module answering its SDO transfers."""
        if self.sim is not None:
            with self.sim.serving():
                self.controller.finish()
        else:
            self.controller.finish()

    def stream_reached(self):
        """Module time at which the first streamed sample was reached (None before)."""
        return self.controller.stream_reached()

    def close(self):
        if self.sim is not None:
            self.sim.close()
        self.bus.shutdown()


def write_plant_csv(path, plant, t_offset, comments=()):
    """plant.csv of ``plant`` (firmware_sim's TailPlant): the ``#`` lines ``comments``,
    the units row, the header, a row per cycle (``t_trajectory``: the module time less
    ``t_offset``, blank without one)."""
    with atomic_open(path) as f:
        write_preamble(f, plant.header(), plant.units(), comments)
        csv.writer(f, lineterminator="\n").writerows(plant.rows(t_offset))
