"""Two ways to run a Controller's cycles, over the same ``step()``.

* :func:`run_lockstep` -- one thread, no sleeping: the controller's step, then (with an
  in-process simulated module) the module's poll and one period of its time. Controller
  time is the cycle count times the period, so two runs give identical logs.
* :func:`run_realtime` -- cycles on the monotonic clock: sleep to just before the slot,
  spin to it, step. A cycle is late when it starts half a period or more after its slot;
  a cycle more than a period late skips the slots it missed rather than bursting. The
  jitter reported is the SYNC's: how far each SYNC-to-SYNC interval is from the period.

Both hold SIGINT and SIGTERM for the run (:class:`~usrt.control.interrupts.StopOnSignals`):
a signal quick-stops the module at the next cycle, the cycles go on until every drive
has confirmed it, and the signal takes its usual effect when the runner returns. An
exception in a cycle (the controller's, the module's or ``on_cycle``'s) quick-stops the
module the same way before it is raised; should the cycles keep failing, the quick stop
is sent once more, bare, and the exception raised.
"""

import gc
import time
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from usrt.control.interrupts import StopOnSignals
from usrt.errors import ControlError


@dataclass
class RunReport:
    cycles: int
    fault: Optional[ControlError]  # a DriveFault, or Interrupted (a signal): why the module was quick-stopped
    wall_s: float
    late_cycles: int = 0
    skipped_slots: int = 0
    period: float = 0.0
    sync_s: List[float] = field(default_factory=list)  # controller time of each SYNC (real time)

    def jitter_s(self):
        """|SYNC interval - period| for every pair of consecutive SYNCs."""
        return np.abs(np.diff(self.sync_s) - self.period)

    def jitter_percentiles(self, q=(50, 99)):
        jitter = self.jitter_s()
        return {p: float(np.percentile(jitter, p)) for p in q} if len(jitter) else {}


def _cycles(controller, cycle):
    """``cycle()`` until it returns False; see the module's note on exceptions."""
    failure = None
    while True:
        try:
            if not cycle():
                break
        except BaseException as e:
            if failure is not None:
                controller.send_quick_stop()
                break
            failure = e
            controller.request_stop(f"{type(e).__name__} in the cycle loop: {e}")
    if failure is not None:
        raise failure


def run_lockstep(controller, module=None, on_cycle=None):
    """Run to the end (or the quick stop). ``module``: a simulated module on the same
    channel (``poll()``, ``advance(dt)``), stepped in between; ``on_cycle(controller)`` is
    called after each step."""
    start = time.perf_counter()
    period = controller.period

    def cycle():
        running = controller.step()
        if on_cycle is not None:
            on_cycle(controller)
        if module is not None:
            module.poll()
            module.advance(period)
        return running

    with StopOnSignals(controller):
        _cycles(controller, cycle)
    return RunReport(controller.cycle, controller.fault, time.perf_counter() - start)


def run_realtime(controller, module=None, on_cycle=None, clock=time.monotonic, sleep=time.sleep):
    # the garbage collector's pauses (milliseconds, at random cycles) are held off for the run
    collecting = gc.isenabled()
    gc.disable()
    try:
        with StopOnSignals(controller):
            return _run_realtime(controller, module, on_cycle, clock, sleep)
    finally:
        if collecting:
            gc.enable()


def _run_realtime(controller, module, on_cycle, clock, sleep):
    period = controller.period
    t0 = clock()
    controller.clock = lambda: clock() - t0
    report = RunReport(0, None, 0.0, period=period)
    slot = t0

    def cycle():
        nonlocal slot
        wait = slot - clock()
        if wait > 0.002:
            sleep(wait - 0.001)
        while clock() < slot:
            pass
        if clock() - slot >= 0.5 * period:
            report.late_cycles += 1
        slot += period
        running = controller.step()
        if controller.sync_time is not None:
            report.sync_s.append(controller.sync_time)
        if on_cycle is not None:
            on_cycle(controller)
        if module is not None:
            module.poll()
            module.advance(period)
        behind = clock() - slot
        if behind > period:
            missed = int(behind // period)
            report.skipped_slots += missed
            slot += missed * period
        return running

    _cycles(controller, cycle)
    report.cycles, report.fault, report.wall_s = controller.cycle, controller.fault, clock() - t0
    return report
