"""A recorded CAN trace (``--can-trace``, or any trace of this protocol python-can reads)
played back into the controller: its decoder, its checks and its phases, with the
setpoints the run was made from, so that a trace from the robot is analysed offline as
the run itself was -- the same ``can_log.csv``, commanded against actual per motor.

The trace is split by who sends each frame, from its COB-ID (CiA 301): the master sends
NMT, SYNC, the RPDOs, the SDO requests and its own heartbeat (``[can] host_node_id``'s);
the drives everything else. The controller
runs on a :class:`ReplayBus`: what it reads is the drives' frames, in the trace's order,
each once the master frames before it have been sent; what it sends must be the
master's next frame in the trace, byte for byte -- the first that is not ends the replay
with a :class:`ReplayError` naming both (a different controller, module file or
trajectory). A lockstep trace replays exactly, to a log identical but for its run line
(the replay is a run of its own). A real-time trace replays with the SYNC read off the
trace (as from the kernel's broadcast manager) and the controller's clock on the
trace's timestamps, so its log's times are the trace's.
"""

import threading

import numpy as np

from usrt.control.runners import run_lockstep
from usrt.errors import ControlError

SYNC_COB = 0x80
_MASTER_FUNCTIONS = (0x0, 0x4, 0x6, 0x8, 0xA, 0xC)  # NMT, RPDO 1-4, SDO request (function code = COB-ID >> 7)


class ReplayError(ControlError):
    """The controller and the trace part ways (or the trace ends first)."""


def sent_by_master(cob, heartbeat=None):
    """``heartbeat``: the COB-ID of the master's own heartbeat."""
    return cob == SYNC_COB or cob == heartbeat or cob >> 7 in _MASTER_FUNCTIONS


def describe(msg):
    return f"0x{msg.arbitration_id:03X} [{bytes(msg.data).hex(' ') or 'no data'}]"


class ReplayBus:
    """The drives' side of a trace, for a controller to read, and its master's side to
    match what the controller sends. ``frames``: python-can Messages in the trace's
    order; ``sync_read``: the SYNCs are read (a real-time run's), not sent; ``heartbeat``:
    the COB-ID of the master's own heartbeat."""

    def __init__(self, frames, sync_read=False, heartbeat=None):
        self.frames, self.sync_read = frames, sync_read
        self.master = [k for k, m in enumerate(frames) if sent_by_master(m.arbitration_id, heartbeat) and
                       not (sync_read and m.arbitration_id == SYNC_COB)]
        self._is_master = {k: i for i, k in enumerate(self.master)}  # trace index -> its place among them
        self._m = 0           # the next master frame the controller is to send (an index into master)
        self._read = 0        # the next frame to look at for reading
        self._now = frames[0].timestamp if frames else 0.0
        self._cond = threading.Condition()
        self.channel_info = "replayed trace"

    def clock(self):
        """The trace's time at the frame last read or matched."""
        return self._now

    def next_send_time(self):
        """The trace's time of the master's next frame (the controller's next send): the
        moment its cycle ran, to within the cycle's work; the last frame's after the last."""
        with self._cond:
            return self.frames[self.master[self._m]].timestamp if self._m < len(self.master) else self._now

    def send(self, msg, timeout=None):
        with self._cond:
            if self._m == len(self.master):
                raise ReplayError(f"the trace ends, and the controller sends {describe(msg)}")
            k = self.master[self._m]
            recorded = self.frames[k]
            if (recorded.arbitration_id, bytes(recorded.data)) != (msg.arbitration_id, bytes(msg.data)):
                raise ReplayError(f"frame {k} of the trace is {describe(recorded)}, the controller sends "
                                  f"{describe(msg)}")
            self._m += 1
            self._now = recorded.timestamp
            self._cond.notify_all()

    def _next_read(self):
        """The index of the next drive frame if every master frame before it has been sent."""
        k = self._read
        while k < len(self.frames) and k in self._is_master and self._is_master[k] < self._m:
            k += 1  # sent already
        self._read = k
        if k == len(self.frames) or k in self._is_master:
            return None
        return k

    def recv(self, timeout=None):
        with self._cond:
            k = self._next_read()
            if k is None and timeout:
                self._cond.wait(timeout)
                k = self._next_read()
            if k is None:
                return None
            self._read = k + 1
            msg = self.frames[k]
            self._now = msg.timestamp
            return msg

    def unplayed(self):
        """(master frames not sent, frames not read) when the controller stopped."""
        with self._cond:
            return len(self.master) - self._m, sum(1 for k in range(self._read, len(self.frames))
                                                   if k not in self._is_master)

    def fileno(self):
        raise NotImplementedError("a replayed trace has no file descriptor")  # (python-can's Notifier asks)

    def shutdown(self):
        pass


class ReplaySync:
    """The SYNC of a real-time trace, read off it: as the kernel's broadcast manager's."""

    on_bus = True
    kind = "read off the trace"
    count = caught_up = 0

    def __init__(self):
        self.lock = threading.Lock()

    def take(self):
        return []


def is_lockstep(frames, period):
    """A lockstep run goes as fast as it can: its SYNCs come much faster than the period."""
    times = np.array([m.timestamp for m in frames if m.arbitration_id == SYNC_COB])
    return len(times) < 2 or float(np.median(np.diff(times))) < 0.5 * period


def replay(controller, log_path=None, comments=()):
    """Bring up, run the cycles and finish ``controller``, made on a :class:`ReplayBus`
    (``sync_read`` for a real-time trace: :func:`is_lockstep`), as the trace says, the
    log into ``log_path`` after the ``#`` lines ``comments``; returns (RunReport, master
    frames not sent, frames not read).

    :raises ReplayError: where the controller and the trace part ways."""
    bus = controller.bus
    if bus.sync_read:
        controller.wall = bus.clock
    if log_path is not None:
        controller.log.open(log_path, comments)
    try:
        controller.bring_up()  # on the controller's own clock, as the run's
        if bus.sync_read:
            # the real-time runner's clock started at its first cycle, whose RPDOs are the next frames sent
            t0 = bus.next_send_time()
            controller.clock = lambda: bus.next_send_time() - t0
            controller.use_sync(ReplaySync())
        try:
            report = run_lockstep(controller)
        finally:
            controller.finish()
    finally:
        controller.log.close()
    return (report,) + bus.unplayed()
