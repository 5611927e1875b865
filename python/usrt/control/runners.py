"""Two ways to run a Controller's cycles, over the same ``step()``.

* :func:`run_lockstep` -- one thread, no sleeping: the controller's step (RPDOs, then its
  own SYNC), then (with an in-process simulated module) the module's poll and one period
  of its time. Controller time is the cycle count times the period, so two runs give
  identical logs.
* :func:`run_realtime` -- the SYNC from python-can's periodic sending
  (:class:`~usrt.control.sync.PeriodicSync`: the kernel's broadcast manager on
  SocketCAN, python-can's thread elsewhere), and the cycles on the monotonic clock, each
  due a fixed offset after a SYNC (:func:`cycle_offset`): the module answers that SYNC,
  the controller reads its TPDOs and sends the RPDOs for the next one. Sleeps go to
  absolute deadlines; a late cycle runs at once while the SYNC it is for is still to
  come, and is skipped for one already gone rather than bursting (the drives reuse their
  last targets meanwhile: missed windows, counted per drive). The garbage collector is held off, and SCHED_FIFO and a
  CPU affinity are taken on request (:mod:`usrt.control.scheduling`).

Both record each cycle's timing (:class:`~usrt.control.cycle_timing.CycleTiming`) and
hold SIGINT, SIGTERM, SIGHUP and SIGQUIT for the run
(:class:`~usrt.control.interrupts.StopOnSignals`):
a signal quick-stops the module at the next cycle, the cycles go on until every drive
has confirmed it, come to rest and been disabled, and the signal takes its usual effect
when the runner returns. An exception in a cycle (the controller's, the module's or
``on_cycle``'s) stops the module the same way before it is raised; should the cycles
keep failing, the quick stop and then Disable Voltage are sent once more outside the
cycle (:meth:`~usrt.control.controller.Controller.send_stop`) and the exception raised.
"""

import math
import time
from dataclasses import dataclass
from typing import Optional

from usrt.control.bus_load import DEFAULT_BITRATE, PDO_BYTES, SYNC_BYTES, frame_bits
from usrt.control.cycle_timing import CycleTiming
from usrt.control.interrupts import StopOnSignals
from usrt.control.scheduling import RealtimeScheduling, sleep_until
from usrt.control.sync import PeriodicSync
from usrt.errors import ControlError

LOCKSTEP = "the controller, after its RPDOs (lockstep)"


@dataclass
class RunReport:
    cycles: int
    fault: Optional[ControlError]  # a DriveFault, or Interrupted (a signal): why the module was quick-stopped
    wall_s: float
    timing: Optional[CycleTiming] = None


def _cycles(controller, cycle):
    """``cycle()`` until it returns False; see the module's note on exceptions."""
    failure = None
    while True:
        try:
            if not cycle():
                break
        except BaseException as e:
            if failure is not None:
                controller.send_stop()
                break
            failure = e
            controller.request_stop(f"{type(e).__name__} in the cycle loop: {e}")
    if failure is not None:
        raise failure


def run_lockstep(controller, module=None, on_cycle=None):
    """Run to the end (or the quick stop). ``module``: a simulated module on the same
    channel (``poll()``, ``advance(dt)``), stepped in between; ``on_cycle(controller)`` is
    called after each step."""
    period = controller.period
    timing = CycleTiming(period, LOCKSTEP)
    clock = time.perf_counter
    start = clock()

    def cycle():
        t0 = clock()
        running = controller.step()
        t1 = clock()
        if on_cycle is not None:
            on_cycle(controller)
        t2 = clock()
        if module is not None:
            module.poll()
            module.advance(period)
        timing.record(0.0, t1 - t0, clock() - t2, t2 - t1)
        return running

    with StopOnSignals(controller):
        _cycles(controller, cycle)
    return RunReport(controller.cycle, controller.fault, clock() - start, timing)


def cycle_offset(controller, wired=True):
    """How long after a SYNC its cycle is due: a tenth of the period (the SYNC producer's
    own latency), and on a wired bus the SYNC and every TPDO answering it on the wire
    (worst-case stuffing, at the bus-load check's bitrate); at most half the period."""
    wire = 0.0
    if wired:
        wire = (frame_bits(SYNC_BYTES) + len(controller.drives) * frame_bits(PDO_BYTES)) / \
            (controller.load.bitrate or DEFAULT_BITRATE)
    return min(0.5 * controller.period, wire + 0.1 * controller.period)


def run_realtime(controller, module=None, on_cycle=None, sync=None, priority=None, cpus=None, wired=True):
    """Run to the end (or the quick stop) on the wall clock. ``sync``: the SYNC producer
    (default: a :class:`PeriodicSync` on the controller's bus); ``priority``, ``cpus``:
    SCHED_FIFO priority and CPU affinity for the cycles (check them first with
    :func:`usrt.control.scheduling.check_realtime`); ``wired``: False for python-can's
    virtual bus, where frames take no time on the wire (:func:`cycle_offset`)."""
    sync = sync or PeriodicSync(controller.bus, controller.period)
    with StopOnSignals(controller), RealtimeScheduling(priority, cpus):
        try:
            return _run_realtime(controller, module, on_cycle, sync, priority, cpus, cycle_offset(controller, wired))
        finally:
            sync.stop()


def _run_realtime(controller, module, on_cycle, sync, priority, cpus, offset):
    period = controller.period
    clock = time.monotonic
    timing = None
    t0 = clock()
    controller.clock = lambda: clock() - t0
    slot = last_slot = 0
    first_sync = None
    controller.use_sync(sync)  # the first cycle sends no SYNC: its RPDOs are for the producer's first
    controller.tpdo_latency = offset

    def cycle():
        nonlocal slot, last_slot, first_sync, timing
        if first_sync is None:
            # the first cycle comes before the first SYNC: the RPDOs it sends are that SYNC's
            woke = deadline = clock()
        else:
            deadline = first_sync + (slot - 1) * period + offset
            sleep_until(deadline)
            # python-can's thread may be late with the SYNC: the cycle follows the SYNC itself
            went = sync.wait_for(slot, period)
            if went is not None and went + offset > deadline:
                deadline = went + offset
                sleep_until(deadline)
            woke = clock()
        if module is not None and first_sync is not None:
            module.poll()  # it answers the SYNCs since the last cycle
            module.advance((slot - last_slot) * period)
        t1 = clock()
        running = controller.step()
        t2 = clock()
        if on_cycle is not None:
            on_cycle(controller)
        t3 = clock()
        if first_sync is None:
            first_sync = sync.start()
            timing = CycleTiming(period, sync.kind, offset)
            timing.priority, timing.cpus = priority, sorted(cpus) if cpus is not None else None
        timing.record(woke - deadline, t2 - t1, t1 - woke, t3 - t2)
        last_slot, slot = slot, slot + 1
        # a cycle past its deadline still runs at once if the SYNC it is for is yet to come;
        # for a SYNC gone already it is skipped (the drives reuse their last targets)
        sent = sync.count if not sync.on_bus else math.floor((clock() - first_sync) / period) + 1
        gone = sent - slot
        if gone > 0:
            timing.skipped_slots += gone
            slot += gone
        return running

    _cycles(controller, cycle)
    timing.sync_caught_up = getattr(sync, "caught_up", 0)
    return RunReport(controller.cycle, controller.fault, clock() - t0, timing)
