"""The controller's record of every cycle: per cycle and motor, what was commanded, what
the drive reported, the following error and the drive's state. Kept in memory as the
run goes (a cycle costs one append) and written whole, atomically, whenever the run
ends -- normally, on a fault or on an exception -- so nothing up to the end is lost."""

from usrt.atomic_files import write_csv
from usrt.control.cia402 import STATES

HEADER = ["cycle", "t", "phase", "motor", "node", "controlword", "commanded_counts", "actual_counts",
          "following_error_counts", "torque_offset_Nm", "torque_actual_Nm", "state"]


class CycleLog:
    """Torques are kept as the drives see them, per mille of each motor's rated torque,
    and written in N m."""

    def __init__(self, motors):
        self.motors = motors
        self.rated = [m.rated_torque * 1e-3 for m in motors]  # N m per mille
        # (cycle, t, phase, commanded, actual, following_error, torque, torque_actual, state, controlword)
        self.cycles = []

    def record(self, cycle, t, phase, commanded, actual, following_error, torque, torque_actual, state, controlword):
        """One cycle; ``torque`` and ``torque_actual`` per mille of the rated torque."""
        self.cycles.append((cycle, t, phase, tuple(commanded), tuple(actual), tuple(following_error), tuple(torque),
                            tuple(torque_actual), tuple(state), tuple(controlword)))

    def __len__(self):
        return len(self.cycles)

    def column(self, name):
        """One quantity as a list of per-cycle tuples (by motor), e.g. ``column("actual")``;
        torques in N m."""
        at = {"commanded": 3, "actual": 4, "following_error": 5, "torque": 6, "torque_actual": 7, "state": 8,
              "controlword": 9}[name]
        if at in (6, 7):
            return [tuple(None if v is None else v * r for v, r in zip(c[at], self.rated)) for c in self.cycles]
        return [c[at] for c in self.cycles]

    def rows(self):
        fmt = lambda v: "" if v is None else str(v)
        for cycle, t, phase, cmd, act, fe, tq, tqa, st, cw in self.cycles:
            for i, m in enumerate(self.motors):
                r = self.rated[i]
                yield [str(cycle), f"{t:.6f}", phase, m.name, str(m.node_id), f"0x{cw[i]:04X}", str(cmd[i]), fmt(act[i]),
                       fmt(fe[i]),
                       f"{tq[i] * r:.6g}", "" if tqa[i] is None else f"{tqa[i] * r:.6g}",
                       STATES[st[i]] if st[i] >= 0 else "UNKNOWN"]

    def write(self, path):
        write_csv(path, HEADER, self.rows())
