"""Every frame of a CAN run, recorded in a standard trace file by python-can's ``Logger``
(the format by the file's extension: ``.blf``, ``.asc``, ``.log`` candump, ``.csv``, and
the others python-can writes), as the master saw them: the frames it sent (``is_rx``
False, stamped as they went out) and the frames it read, in the order it read them, with
the bus's timestamps. With a SYNC from python-can's thread, the SYNCs are the master's
too, stamped as they go out; from the kernel's broadcast manager they come in as read.

The trace streams into ``<name>.partial.<ext>`` beside its path while the run goes and is
renamed to its path when it ends (as the cycle log: a trace file is a whole run; a
partial one, a run that was killed). :mod:`usrt.control.replay` plays one back.
"""

import os
import threading
import time

import can

from usrt.control.cycle_log import partial_path

#: trace formats by extension, as python-can writes and reads them
TRACE_FORMATS = (".blf", ".asc", ".log", ".csv", ".trc")


class TracingBus:
    """A python-can bus whose frames, both ways, also go to a trace once :meth:`start`
    has opened one; everything else is the wrapped bus's."""

    def __init__(self, bus):
        self._bus = bus
        self._writer = None
        self._lock = threading.Lock()  # the cycle, the bring-up's notifier and the SYNC thread write to it
        self.path = None
        self.frames = 0

    def start(self, path):
        """Record from now on into ``path`` (its partial name until :meth:`stop`).

        :raises ValueError: for an extension python-can has no writer for."""
        self.stop()
        self.path = os.fspath(path)
        self._writer = can.Logger(partial_path(self.path))
        self.frames = 0
        return self

    def _record(self, msg):
        with self._lock:
            if self._writer is not None:
                self._writer.on_message_received(msg)
                self.frames += 1

    def send(self, msg, timeout=None):
        self._bus.send(msg, timeout)
        if self._writer is not None:
            # the cycle refills its messages: the trace keeps a copy as it went out
            self._record(can.Message(timestamp=time.time(), arbitration_id=msg.arbitration_id, data=bytes(msg.data),
                                     is_extended_id=msg.is_extended_id, is_remote_frame=msg.is_remote_frame,
                                     is_rx=False, channel=msg.channel))

    def recv(self, timeout=None):
        msg = self._bus.recv(timeout)
        if msg is not None and self._writer is not None:
            self._record(msg)
        return msg

    def stop(self):
        """Close the trace and give it its name (none if it holds no frame)."""
        with self._lock:
            writer, self._writer = self._writer, None
        if writer is None:
            return
        writer.stop()
        partial = partial_path(self.path)
        if self.frames:
            os.replace(partial, self.path)
        else:
            os.unlink(partial)

    def __getattr__(self, name):
        return getattr(self._bus, name)
