"""The SYNC producer of a real-time run: python-can's periodic sending, so that the
SYNC period does not depend on the controller's own loop.

``bus.send_periodic`` runs on SocketCAN in the kernel's broadcast manager (BCM), timed
by the kernel, independent of Python; the controller sees each SYNC among the frames it
reads (the kernel loops the BCM's frames back to the other sockets on the interface),
with the kernel's receive timestamp. On interfaces without one -- ``send_periodic``
gives python-can's ``ThreadBasedCyclicSendTask`` -- that same task class runs the SYNC
on its absolute schedule (``time.perf_counter``) through :meth:`PeriodicSync.send`,
which stamps each SYNC as it goes out under :attr:`PeriodicSync.lock`; the controller
sends its RPDOs under the same lock and stamps them there too, so which came first is
exact, and reads the SYNCs' times with :meth:`PeriodicSync.take`. Either way a SYNC's
time is on ``time.time()``'s clock, the clock of the frames' timestamps.

In lockstep runs the controller sends the SYNC itself, after the RPDOs of its cycle, and
no producer is involved.
"""

import threading
import time
from collections import deque

import can

SYNC_COB = 0x80

KERNEL = "kernel broadcast manager (bus.send_periodic)"
THREAD = "python-can thread (bus.send_periodic)"


class PeriodicSync:
    """SYNC every ``period`` s on ``bus`` from :meth:`start` to :meth:`stop`.

    ``on_bus``: True when the SYNC frames come back among the frames received (the
    kernel's), False when the producer reports them (:meth:`take`); ``kind`` says which.
    """

    def __init__(self, bus, period):
        self.bus, self.period = bus, period
        self.message = can.Message(arbitration_id=SYNC_COB, data=b"", is_extended_id=False)
        self.lock = threading.Lock()  # a SYNC and a cycle's RPDOs go out one after the other, stamped
        self._sent = threading.Condition(self.lock)
        self.count = 0                # SYNCs the thread has sent (the kernel's are not counted here)
        self.caught_up = 0            # SYNCs python-can's thread made up after a stall, left out
        self.last_monotonic = None    # time.monotonic() of the last of them
        self._times = deque()
        self.task = None
        self.kind = None
        self.on_bus = False

    def start(self):
        """Start sending; returns the ``time.monotonic()`` of the first SYNC (sent at once)."""
        probe = self.bus.send_periodic(self.message, self.period, autostart=False, store_task=False)
        if isinstance(probe, can.broadcastmanager.ThreadBasedCyclicSendTask):
            # python-can's thread (the probe never started: nothing went out), sending through send()
            self.kind, self.on_bus = THREAD, False
            self.task = can.broadcastmanager.ThreadBasedCyclicSendTask(self, threading.Lock(), self.message,
                                                                       self.period, autostart=False)
        else:
            self.kind, self.on_bus = KERNEL, True
            self.task = probe
        started = time.monotonic()
        self.task.start()
        return started

    def send(self, message, timeout=None):
        """One SYNC, from python-can's thread: sent and stamped under :attr:`lock` -- unless
        it comes less than half a period after the last one: python-can's thread makes up
        the SYNCs a stall cost it in a burst, which drives take for a wrong SYNC period;
        those are left out (``caught_up``), the stall shows as one long interval."""
        with self._sent:
            if self.last_monotonic is not None and time.monotonic() - self.last_monotonic < 0.5 * self.period:
                self.caught_up += 1
                return
            self.bus.send(message, timeout)
            self._times.append(time.time())
            self.last_monotonic = time.monotonic()
            self.count += 1
            self._sent.notify_all()

    def wait_for(self, count, timeout):
        """The thread's: until it has sent ``count`` SYNCs (at most ``timeout`` s); returns
        the time.monotonic() the last one went out, None from the kernel's (its timing is
        the kernel's own: nothing to wait for)."""
        if self.on_bus:
            return None
        with self._sent:
            self._sent.wait_for(lambda: self.count >= count, timeout)
            return self.last_monotonic

    def take(self):
        """The times of the SYNCs the thread has sent since the last call (none from the
        kernel's: those are read off the bus)."""
        times = self._times
        return [times.popleft() for _ in range(len(times))]

    def stop(self):
        """No SYNC after this returns."""
        if self.task is None:
            return
        self.task.stop()
        thread = getattr(self.task, "thread", None)
        if thread is not None:
            thread.join(2 * self.period + 0.1)
        self.task = None
