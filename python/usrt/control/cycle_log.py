"""The controller's record of every cycle: per cycle and motor, what was commanded, what
the drive reported, the following error and the drive's state.

Streamed to disk as the run goes, not held in memory: each cycle's rows are written and
flushed when the cycle ends, into ``<name>.partial.csv`` beside the log's path, so a
crash (even SIGKILL) keeps every cycle up to the last one. When the run ends -- normally,
on a fault, a signal or an exception -- :meth:`CycleLog.close` syncs the file and renames
it to the log's path: ``can_log.csv`` is always a whole run, and a ``.partial.csv`` left
behind is a run that was killed. Kept in memory only on request (``keep=True``: tests,
short interactive runs).

The file starts as every CSV of a run does (:mod:`usrt.csv_table`): the run's ``#``
line when given one, the ``# units:`` row, then the header.
"""

import csv
import os

from usrt.control.cia402 import STATES
from usrt.csv_table import write_preamble

HEADER = ["cycle", "t", "phase", "motor", "node", "controlword", "commanded_counts", "actual_counts",
          "following_error_counts", "torque_offset_Nm", "torque_actual_Nm", "state", "velocity_offset_counts_s"]
UNITS = ["-", "s", "-", "-", "-", "-", "counts", "counts", "counts", "N m", "N m", "-", "counts/s"]


def partial_path(path):
    """Where the log of ``path`` streams until the run ends: ``can_log.partial.csv``."""
    root, ext = os.path.splitext(os.fspath(path))
    return f"{root}.partial{ext or '.csv'}"


class CycleLog:
    """Torques are kept as the drives see them, per mille of each motor's rated torque,
    and written in N m. Without a path (:meth:`open`) nothing is written."""

    def __init__(self, motors, keep=False):
        self.motors = motors
        self.rated = [m.rated_torque * 1e-3 for m in motors]  # N m per mille
        self._labels = [(m.name, str(m.node_id)) for m in motors]
        self.keep = keep
        # with keep: (cycle, t, phase, commanded, actual, following_error, torque, torque_actual, state, controlword)
        self.cycles = []
        self.count = 0
        self.path = self._file = self._writer = None

    def open(self, path, comments=()):
        """Stream from now on into :func:`partial_path` of ``path`` (renamed on
        :meth:`close`), after the ``#`` lines ``comments`` (the run's, see
        :func:`usrt.csv_table.run_comments`) and the units row."""
        self.close()
        self.path = os.fspath(path)
        self._file = open(partial_path(self.path), "w", newline="")
        self._writer = csv.writer(self._file, lineterminator="\n")
        write_preamble(self._file, HEADER, UNITS, comments)
        self._file.flush()
        return self

    @property
    def active(self):
        """Anything to keep or write a cycle into: without, :meth:`record` only counts."""
        return self.keep or self._writer is not None

    def record(self, cycle, t, phase, commanded, actual, following_error, torque, torque_actual, state, controlword,
               velocity):
        """One cycle; ``torque`` and ``torque_actual`` per mille of the rated torque,
        ``velocity`` (the velocity offset) counts/s."""
        self.count += 1
        if self.keep:
            self.cycles.append((cycle, t, phase, tuple(commanded), tuple(actual), tuple(following_error),
                                tuple(torque), tuple(torque_actual), tuple(state), tuple(controlword),
                                tuple(velocity)))
        if self._writer is not None:
            self._writer.writerows(self._rows(cycle, t, phase, commanded, actual, following_error, torque,
                                              torque_actual, state, controlword, velocity))
            self._file.flush()

    def _rows(self, cycle, t, phase, cmd, act, fe, tq, tqa, st, cw, v):
        fmt = lambda v: "" if v is None else str(v)
        cycle, t = str(cycle), f"{t:.6f}"
        for i, (name, node) in enumerate(self._labels):
            r = self.rated[i]
            yield [cycle, t, phase, name, node, f"0x{cw[i]:04X}", str(cmd[i]), fmt(act[i]), fmt(fe[i]),
                   f"{tq[i] * r:.6g}", "" if tqa[i] is None else f"{tqa[i] * r:.6g}",
                   STATES[st[i]] if st[i] >= 0 else "UNKNOWN", str(v[i])]

    def close(self):
        """End the file: synced and renamed to the log's path; with no cycle in it, removed
        (there is no log of a run that never cycled). Safe to call more than once."""
        if self._file is None:
            return
        f, partial = self._file, partial_path(self.path)
        self._file = self._writer = None
        try:
            f.flush()
            os.fsync(f.fileno())
        finally:
            f.close()
        if self.count:
            os.replace(partial, self.path)
        else:
            os.unlink(partial)

    def __len__(self):
        return self.count

    def column(self, name):
        """One quantity as a list of per-cycle tuples (by motor), e.g. ``column("actual")``;
        torques in N m. Needs ``keep=True``."""
        if not self.keep:
            raise ValueError("the cycles were not kept in memory (CycleLog(keep=True)); read the log file")
        at = {"commanded": 3, "actual": 4, "following_error": 5, "torque": 6, "torque_actual": 7, "state": 8,
              "controlword": 9, "velocity": 10}[name]
        if at in (6, 7):
            return [tuple(None if v is None else v * r for v, r in zip(c[at], self.rated)) for c in self.cycles]
        return [c[at] for c in self.cycles]
