"""Every frame of a CAN run, recorded in a standard trace file by python-can's ``Logger``
(the format by the file's extension: ``.blf``, ``.asc``, ``.log`` candump, ``.csv``, and
the others python-can writes), as the master saw them: the frames it sent (``is_rx``
False, stamped as they went out) and the frames it read, in the order it read them, with
the bus's timestamps. With a SYNC from python-can's thread, the SYNCs are the master's
too, stamped as they go out; from the kernel's broadcast manager they come in as read.

The trace streams into ``<name>.partial.<ext>`` beside its path while the run goes and is
renamed to its path when it ends (as the cycle log: a trace file is a whole run; a
partial one, a run that was killed). :mod:`usrt.control.replay` plays one back.

A trace that cannot be written (a full disk) never fails a send or a read: the frame
goes out (or in) as it would untraced, the recording ends there, and :meth:`TracingBus.stop`
-- after the run, the drives secured -- removes the partial file and raises.
"""

import os
import threading
import time

import can

from usrt.control.cycle_log import partial_path

#: trace formats by extension, as python-can writes and reads them
TRACE_FORMATS = (".blf", ".asc", ".log", ".csv", ".trc")


class TraceNotWritten(OSError):
    """The trace ``path`` could not be written (``failure``: a full disk): the run went on untraced."""

    def __init__(self, path, failure):
        super().__init__(f"the CAN trace {path} could not be written ({failure}); the run went on untraced")
        self.path, self.failure = path, failure


class TracingBus:
    """A python-can bus whose frames, both ways, also go to a trace once :meth:`start`
    has opened one; everything else is the wrapped bus's."""

    def __init__(self, bus):
        self._bus = bus
        self._writer = None
        self._lock = threading.Lock()  # the cycle, the bring-up's notifier and the SYNC thread write to it
        self.path = None
        self.frames = 0
        self.failure = None  # the exception that ended the recording early

    def start(self, path):
        """Record from now on into ``path`` (its partial name until :meth:`stop`).

        :raises ValueError: for an extension python-can has no writer for."""
        self.stop()
        self.path = os.fspath(path)
        self._writer = can.Logger(partial_path(self.path))
        self.frames = 0
        self.failure = None
        return self

    def _record(self, msg):
        with self._lock:
            writer = self._writer
            if writer is not None:
                try:
                    writer.on_message_received(msg)
                except Exception as e:  # the trace is given up, never the frame's send or read
                    self.failure, self._writer = e, None
                    try:
                        writer.stop()
                    except Exception:
                        pass
                else:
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
        """Close the trace and give it its name (none if it holds no frame).

        :raises TraceNotWritten: naming the trace, when its recording failed (its partial file removed)."""
        with self._lock:
            writer, self._writer = self._writer, None
            failure, self.failure = self.failure, None
        if failure is not None:
            partial = partial_path(self.path)
            if os.path.lexists(partial):
                os.unlink(partial)
            raise TraceNotWritten(self.path, failure) from failure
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
