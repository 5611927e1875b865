"""Playing a Solution on the actuation module over CAN (``usrt-run --can``,
:meth:`usrt.Solution.stream`): the cycle-rate setpoints, the bus, the controller and,
optionally, the simulated module (:class:`usrt.control.streaming.StreamRun`), then the
run and the summary's ``can`` section.

Every check that can refuse the run -- motor limits, the bus load at the one bitrate the
bus opens at, the bus itself, the simulator's options -- happens when the stream is
prepared, before anything is sent or written. SIGINT, SIGTERM, SIGHUP and SIGQUIT are
StreamRun's business while it runs (every drive quick-stopped); ``usrt-run`` holds them a
layer further out, to write its summary and exit with 128 + the signal's number.
"""

import csv
import os
import signal

import numpy as np

from usrt.control.can_trace import TraceNotWritten
from usrt.csv_table import run_comments
from usrt.errors import ControlError, InputError

CAN_LOG_CSV, PLANT_CSV = "can_log.csv", "plant.csv"


def cycle_setpoints(solution, rate=None, with_taut=False):
    """The setpoints of ``solution`` at the cycle rate (``rate``, default its module's),
    as the CAN run streams them open loop (and, ``with_taut``, the taut sets at their
    samples).

    :raises InputError: for a solution with unsolved samples, a rate refused, a setpoint
        beyond a motor's limit."""
    module = solution.module
    if not solution.solved.all():
        raise InputError("--can needs every sample solved; fix the failing samples first")
    if rate is not None:
        module.can.rate_hz = rate
        module.can.validate()
    tension = np.where(np.isfinite(solution.motor_tensions), solution.motor_tensions, 0.0)  # what the motors hold
    t, delta, T, taut = module.resample(solution.t, solution.delta, tension, solution.taut_sets)
    setpoints = module.setpoints(t, delta, T, taut)
    return (setpoints, taut) if with_taut else setpoints


class SolutionStream:
    """A prepared CAN run of ``solution`` (every sample solved).

    ``config``: python-can's bus configuration (:func:`usrt.control.can_bus.bus_config`;
    its bitrate is the bus-load check's); ``sim``: run the simulated module in-process
    with ``faults`` (fault specs), ``seed`` and, with ``plant`` (a dict of ``stiffness``,
    ``damping``), the tail itself behind the drives; ``rate``: the cycle rate (default
    the module's); ``refuse_saturation``: refuse a torque feed-forward at a limit and
    quick-stop on a drive at it; ``rt_priority``, ``rt_cpus``: SCHED_FIFO priority and CPU
    affinity of a real-time run's cycles; ``can_trace``: record every frame into this
    trace file (a bare name: in the run's folder); ``feedback_gain``, ``estimator``: the
    feedback on the estimated shape (default the module's ``[control]`` table's; gain 0:
    open loop); ``dynamic_feed_forward``: stream the commands learnt on the dynamic model
    (:mod:`usrt.control.tracking`; the cables' stiffness from ``[control]``, else the
    plant's).

    :raises InputError: nothing was sent."""

    def __init__(self, solution, config, sim=False, faults=(), seed=0, plant=None, rate=None,
                 refuse_saturation=False, rt_priority=None, rt_cpus=None, can_trace=None, feedback_gain=None,
                 estimator=None, dynamic_feed_forward=False):
        from usrt.control.streaming import StreamRun
        from usrt.control.tracking import prepare_tracking
        from usrt.tail import Tail

        module = solution.module
        module.can.refuse_torque_saturation |= refuse_saturation
        setpoints, taut = cycle_setpoints(solution, rate, with_taut=True)
        control = module.control
        if feedback_gain is not None:
            control.feedback_gain = feedback_gain
        if estimator is not None:
            control.estimator = estimator
        if control.cable_stiffness is None and plant is not None and sim:
            control.cable_stiffness = plant["stiffness"]
        control.validate()
        self.tracking = prepare_tracking(Tail(solution.params), module, setpoints, solution.t, solution.q, taut,
                                         control, dynamic_feed_forward,
                                         plant["damping"] if plant is not None and sim else 50.0)
        setpoints = self.tracking.setpoints
        self.solution, self.config, self.sim = solution, config, sim
        self._closed = True
        self._timing = None
        rt = dict(rt_priority=rt_priority, rt_cpus=rt_cpus, tracing=can_trace is not None,
                  feedback=self.tracking.feedback)
        self.can_trace = can_trace
        if not sim:
            self.stream_run = StreamRun(module, setpoints, config, **rt)
        else:
            tail_plant = None
            if plant is not None:
                tail_plant = dict(tail=Tail(solution.params), stiffness=plant["stiffness"], damping=plant["damping"])
            self.stream_run = StreamRun(module, setpoints, config, sim=True, faults=list(faults), seed=seed,
                                        plant=tail_plant, **rt)
        self._closed = False
        # the simulated module's fault plan, where it has one (firmware_sim's): its timed faults
        self.fault_times = _fault_times(getattr(self.stream_run.sim, "faults", None))

    @property
    def controller(self):
        return self.stream_run.controller

    @property
    def plant(self):
        return self.stream_run.plant

    def run(self, folder, realtime=None):
        """Stream; ``can_log.csv`` (and with a plant ``plant.csv``) into ``folder``;
        ``realtime`` as :meth:`StreamRun.run <usrt.control.streaming.StreamRun.run>` has it
        (default: lockstep with the simulated module, real time without). Returns the
        summary's ``can`` section and the failure (None if none; a trace that could not be
        written is the failure of a run that had none other, and in ``section["trace"]["error"]``).

        :raises InputError: for lockstep without the simulated module; nothing is sent."""
        from usrt.control.controller import emcy_description

        stream, config = self.stream_run, self.config
        c = stream.controller
        if realtime is None:
            realtime = not self.sim
        section = {"interface": config.get("interface"), "channel": config.get("channel"), "bitrate": c.load.bitrate,
                   "rate_hz": 1 / c.period, "mode": "real time" if realtime else "lockstep",
                   "bus_load_percent": 100 * c.load.fraction, "simulated_module": bool(self.sim),
                   "control": self.tracking.summary()}
        failure = None
        log_path = os.path.join(folder, CAN_LOG_CSV)
        try:
            trace = self.can_trace
            if trace is not None and not os.path.dirname(trace):
                trace = os.path.join(folder, trace)
            report = stream.run(realtime=realtime, log_path=log_path, trace_path=trace,
                                comments=run_comments(self.solution.summary, "the drives, cycle by cycle"))
            if trace is not None:
                section["trace"] = {"file": self.can_trace, "frames": stream.tracer.frames}
            failure = report.fault
            section.update(cycles=report.cycles, wall_s=report.wall_s, timing=report.timing.summary(c))
            self._timing = report.timing.series(c)
        except ControlError as e:
            failure = e
            section.update(cycles=c.cycle)
        except TraceNotWritten as e:  # after the run, the drives secured and can_log.csv written
            e = TraceNotWritten(self.can_trace, e.failure)  # named as given, not in the staging folder
            failure = c.fault if c.fault is not None else e
            section.update(cycles=c.cycle)
            section["trace"] = {"file": self.can_trace, "frames": stream.tracer.frames, "error": str(e)}
        finally:
            try:
                if self.plant is not None:
                    reached = stream.stream_reached()
                    # t_trajectory: on the trajectory's own axis, which need not start at 0
                    offset = None if reached is None else reached - float(self.solution.t[0])
                    self._write_plant_csv(os.path.join(folder, PLANT_CSV), offset)
            finally:
                self.close()
        section["max_following_error_counts"] = _max_following_error(log_path, failure)
        section["torque_saturation"] = dict(c.saturation(), streamed_samples=len(c.positions),
                                            refused=c.settings.refuse_torque_saturation)
        section["drive_states"] = {d.motor.name: d.state_name for d in c.drives}
        section["not_confirmed_disabled"] = dict(c.not_disabled)  # by neither TPDO nor SDO: the state last known
        section["found_powered_at_bring_up"] = dict(c.found_powered)  # stopped and disabled before configuring
        section["error_frames"] = c.error_frames
        section["boot_s"] = {str(node): t for node, t in sorted(c.boot_s.items())}
        section["sync_loss_monitored"] = {str(node): on for node, on in sorted(c.sync_loss_monitored.items())}
        section["host_loss_monitored"] = {str(node): on for node, on in sorted(c.host_loss_monitored.items())}
        section["emcy"] = [{"cycle": cycle, "node": d.motor.node_id, "motor": d.motor.name, "code": f"0x{code:04X}",
                            "description": emcy_description(code), "error_register": f"0x{register:02X}",
                            "data": data.hex()} for cycle, d, code, register, data in c.emcy_log]
        if failure is not None:
            section["fault"] = {"message": str(failure), "node": getattr(failure, "node", None),
                                "reason": getattr(failure, "reason", str(failure)),
                                "cycle": getattr(failure, "cycle", None)}
            if getattr(failure, "signal", None) is not None:
                section["fault"]["signal"] = signal.Signals(failure.signal).name
        end = c.cycle * c.period
        missed = {what: at for what, at in self.fault_times.items() if at > end}
        if missed:
            section["faults_not_reached"] = {what: f"due at {at:g} s, but the run ended at {end:.3f} s of module time"
                                             for what, at in missed.items()}
        return section, failure

    def timing_series(self):
        """The run's timing as :func:`usrt.plots.can_timing` draws it; None before a run."""
        return self._timing

    def _write_plant_csv(self, path, offset):
        from usrt.control.streaming import write_plant_csv

        write_plant_csv(path, self.plant, offset, run_comments(self.solution.summary, "the plant behind the drives"))

    def plant_summary(self):
        """Achieved against planned over the streamed window: joint angles, tensions (not
        for a kinematic plan: it has none), tail tip."""
        stream, plant, solution = self.stream_run, self.plant, self.solution
        section = {"cable_stiffness_N_per_m": plant.plant.stiffness, "cable_damping_N_s_per_m": plant.plant.damping,
                   "ida": plant.plant.stats}
        reached = stream.stream_reached()
        if reached is None:
            return section
        tr = solution.t
        t = np.array(plant.t) - reached + tr[0]
        inside = (t >= tr[0] - 1e-9) & (t <= tr[-1] + 1e-9)
        if not inside.any():
            return section
        q = solution.q
        achieved_q = np.array(plant.q)[inside]
        planned_q = np.array([np.interp(t[inside], tr, q[:, i]) for i in range(q.shape[1])]).T
        tip = lambda x: plant.tail.kinematics(x)["disks"][-1]
        tip_error = [np.linalg.norm(tip(a) - tip(b)) for a, b in zip(achieved_q, planned_q)]
        section.update(max_joint_angle_error_rad=float(np.abs(achieved_q - planned_q).max()),
                       max_tip_error_m=float(max(tip_error)),
                       rms_tip_error_m=float(np.sqrt(np.mean(np.square(tip_error)))))
        if solution.model == "kinematic":
            section["max_tension_error_N"] = None
            section["tension_error"] = "the kinematic model plans no tensions"
        else:
            T = solution.T
            achieved_T = np.array(plant.T)[inside].reshape(len(achieved_q), -1)
            planned_T = np.array([np.interp(t[inside], tr, col) for col in T.reshape(len(T), -1).T]).T
            section["max_tension_error_N"] = float(np.abs(achieved_T - planned_T).max())
        return section

    def plant_window(self):
        """(t on the trajectory's axis, q, T) of the plant, None before the stream."""
        reached = self.stream_run.stream_reached()
        if self.plant is None or reached is None:
            return None
        t = np.array(self.plant.t) - reached + float(self.solution.t[0])
        return t, np.array(self.plant.q), np.array(self.plant.T)

    def close(self):
        """Shut the buses and the simulated module down; safe to call more than once."""
        if not self._closed:
            self._closed = True
            self.stream_run.close()


def _fault_times(plan):
    """What each timed fault of a firmware_sim FaultPlan does, with its module time (s);
    nothing for a simulated module without one."""
    times = {}
    if plan is None or not hasattr(plan, "drives"):
        return times
    for node, d in sorted(plan.drives.items()):
        if d.silent_at is not None:
            times[f"drive {node} going silent" + (" (heartbeat)" if d.heartbeat_only else "")] = d.silent_at
        if d.emcy_at is not None:
            times[f"drive {node}'s EMCY 0x{d.emcy_code:04X}"] = d.emcy_at
    if plan.drop_fraction and plan.drop_from:
        times["the frame drops"] = plan.drop_from
    if plan.master_send_errors_at is not None:
        times["the master's send errors"] = plan.master_send_errors_at
    return times


def _max_following_error(log_path, failure):
    """The largest |following error| of the streamed cycles and of the cycle that
    detected a fault (whose sample the controller's own figure leaves out), from the
    log; None when nothing was streamed."""
    if not os.path.exists(log_path):
        return None
    cycle = getattr(failure, "cycle", None)
    largest = None
    with open(log_path, newline="") as f:
        for r in csv.DictReader(line for line in f if not line.startswith("#")):
            if r["following_error_counts"] and (r["phase"] == "stream" or (cycle is not None and
                                                                            int(r["cycle"]) == cycle)):
                e = abs(int(r["following_error_counts"]))
                largest = e if largest is None or e > largest else largest
    return largest
